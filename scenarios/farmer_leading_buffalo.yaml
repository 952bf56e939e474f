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
# regression gates with the shipped 4:3 detector (NMS box merging 0.6), the shipped encoder and
# deep SORT, measured 2026-12-17 (IDSW 0, IDF1 0.988, HOTA 0.797, mIoU 0.891)
# minus a margin (0.03; IDSW + 1, kept at 0 where it measured 0)
expect:
  detection.mIoU: {min: 0.86}
  tracking.IDF1: {min: 0.95}
  tracking.IDSW: {max: 0}
  tracking.HOTA: {min: 0.76}
