description: Two farmers wade across in opposite directions and pass each other, one hiding the other.
seed: 11
duration: 14.0
tags: [ci]
transplanter: {speed: 0.5, start_pass: 8, start_along: 10.0}
actors:
  - kind: farmer
    height: 1.65
    hat: true
    start: [12.0, 5.5]
    heading: -90
    script:
      - walk_to: [12.0, -5.5]
        speed: 0.8
  - kind: farmer
    height: 1.78
    hat: false
    start: [15.0, -6.0]
    heading: 90
    script:
      - walk_to: [15.0, 6.0]
        speed: 0.9
# regression gates for the shipped weights (measured values minus a margin; the
# issue-6 goals, e.g. IDF1 >= 0.95 here, are not reached yet: see assets/models/*.md)
expect:
  detection.mIoU: {min: 0.77}
  tracking.IDF1: {min: 0.93}
  tracking.IDSW: {max: 1}
  tracking.HOTA: {min: 0.70}
