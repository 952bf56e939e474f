description: >-
  Error-model fit scene (near range): a farmer walks at 0.5 m/s toward the machine,
  +0.3 m beside its path, while the machine drives at 0.0 m/s, until the body runs
  past the image's bottom edge.
seed: 42
duration: 12.0
transplanter: {speed: 0.0, start_pass: 8, start_along: 6.0}
actors:
  - kind: farmer
    start: [7.0, 0.3]
    heading: 180
    script:
      - walk_to: [-4.0, 0.3]
        speed: 0.5
