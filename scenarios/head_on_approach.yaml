description: A farmer walks straight toward the machine along its path.
seed: 51
duration: 10.0
tags: [ci]
transplanter: {speed: 0.7, start_pass: 8, start_along: 6.0}
actors:
  - kind: farmer
    height: 1.72
    hat: true
    start: [16.0, 0.0]
    heading: 180
    script:
      - walk_to: [-4.0, 0.0]
        speed: 0.8
# regression gates for the shipped weights (measured values minus a margin; the
# issue-6 goals, e.g. IDF1 >= 0.95 here, are not reached yet: see assets/models/*.md)
expect:
  detection.mIoU: {min: 0.81}
  tracking.IDF1: {min: 0.91}
  tracking.IDSW: {max: 1}
  tracking.HOTA: {min: 0.76}
