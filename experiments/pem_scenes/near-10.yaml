description: >-
  Error-model fit scene (near range): a buffalo walks at 0.6 m/s toward the machine,
  +0.4 m beside its path, while the machine drives at 0.3 m/s, until the body runs
  past the image's bottom edge.
seed: 50
duration: 12.0
transplanter: {speed: 0.3, start_pass: 8, start_along: 6.0}
actors:
  - kind: buffalo
    start: [10.0, 0.4]
    heading: 180
    script:
      - walk_to: [-4.0, 0.4]
        speed: 0.6
