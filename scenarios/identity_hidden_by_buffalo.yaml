description: A farmer walks behind a grazing water buffalo and is hidden by it for a few seconds, then walks on.
seed: 53
duration: 16.0
tags: [identity]
transplanter: {speed: 0.3, start_pass: 8, start_along: 8.0}
actors:
  - kind: buffalo
    start: [11.0, 0.5]
    heading: 90
    posture: graze
    script:
      - posture: graze
        for: 20.0
  - kind: farmer
    height: 1.6
    hat: true
    start: [15.5, -5.0]
    heading: 90
    script:
      - walk_to: [15.5, 5.5]
        speed: 0.7
# regression gates with the shipped 4:3 detector (NMS box merging 0.6), the shipped encoder and
# deep SORT, measured 2026-12-17 (IDSW 0, IDF1 0.935, HOTA 0.797, mIoU 0.843)
# minus a margin (0.03; IDSW + 1, kept at 0 where it measured 0)
expect:
  detection.mIoU: {min: 0.81}
  tracking.IDF1: {min: 0.90}
  tracking.IDSW: {max: 0}
