description: >-
  Error-model fit scene (near range): a farmer walks at 0.9 m/s toward the machine,
  +0.5 m beside its path, while the machine drives at 0.35 m/s, until the body runs
  past the image's bottom edge.
seed: 45
duration: 12.0
transplanter: {speed: 0.35, start_pass: 8, start_along: 6.0}
actors:
  - kind: farmer
    hat: true
    start: [11.0, 0.5]
    heading: 180
    script:
      - walk_to: [-4.0, 0.5]
        speed: 0.9
