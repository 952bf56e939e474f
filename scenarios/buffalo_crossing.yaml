description: A water buffalo wades slowly across the path 14 m ahead, then stops to graze.
seed: 21
duration: 16.0
tags: [ci]
transplanter: {speed: 0.6, start_pass: 8, start_along: 8.0}
actors:
  - kind: buffalo
    shoulder: 1.4
    start: [15.0, -7.0]
    heading: 80
    script:
      - walk_to: [16.0, 3.0]
        speed: 0.6
      - posture: graze
        for: 6.0
# regression gates with the shipped 4:3 detector (NMS box merging 0.6), the shipped encoder and
# deep SORT, measured 2026-12-17 (IDSW 0, IDF1 0.994, HOTA 0.912, mIoU 0.929)
# minus a margin (0.03; IDSW + 1, kept at 0 where it measured 0)
expect:
  detection.mIoU: {min: 0.89}
  detection.AP50: {min: 0.97}
  tracking.IDF1: {min: 0.96}
  tracking.IDSW: {max: 0}
  tracking.HOTA: {min: 0.88}
