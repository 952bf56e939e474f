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
# regression gates with the shipped 4:3 detector (NMS box merging 0.6), the shipped encoder and
# deep SORT, measured 2026-12-17 (IDSW 0, IDF1 0.967, HOTA 0.748, mIoU 0.822)
# minus a margin (0.03; IDSW + 1, kept at 0 where it measured 0)
expect:
  detection.mIoU: {min: 0.79}
  tracking.IDF1: {min: 0.93}
  tracking.IDSW: {max: 0}
  tracking.HOTA: {min: 0.71}
