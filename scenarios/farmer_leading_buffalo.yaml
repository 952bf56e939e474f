description: A farmer leads a water buffalo across the field ahead of the machine.
seed: 31
duration: 18.0
tags: [ci]
transplanter: {speed: 0.5, start_pass: 8, start_along: 8.0}
actors:
  - kind: farmer
    height: 1.7
    hat: true
    start: [14.0, -8.0]
    heading: 90
    script:
      - walk_to: [14.0, 8.0]
        speed: 0.8
  - kind: buffalo
    start: [14.0, -10.8]
    heading: 90
    script:
      - follow: {actor: 1, distance: 2.6, speed: 0.9}
# regression gates for the shipped weights (measured values minus a margin; the
# issue-6 goals, e.g. IDF1 >= 0.95 here, are not reached yet: see assets/models/*.md)
expect:
  detection.mIoU: {min: 0.84}
  tracking.IDF1: {min: 0.96}
  tracking.IDSW: {max: 1}
  tracking.HOTA: {min: 0.75}
