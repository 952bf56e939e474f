description: A farmer wades across the machine's path about 8 m ahead while it drives.
seed: 7
duration: 12.0
tags: [ci]
camera: {rate: 10}
transplanter: {speed: 0.7, start_pass: 8, start_along: 10.0}
actors:
  - kind: farmer
    height: 1.7
    hat: true
    start: [11.0, -5.0]
    heading: 90
    script:
      - walk_to: [11.0, 5.0]
        speed: 0.9
      - pause: 2.0
# regression gates for the shipped weights (measured values minus a margin): the
# issue-6 goals IDSW 0 and IDF1 >= 0.95 are met and gated; HOTA >= 0.80 is not yet
# (0.664 measured: see assets/models/*.md)
expect:
  detection.mIoU: {min: 0.79}
  tracking.IDF1: {min: 0.95}
  tracking.IDSW: {max: 0}
  tracking.HOTA: {min: 0.73}
