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
# regression gates with the shipped 4:3 detector (NMS box merging 0.6), the shipped encoder and
# deep SORT, measured 2026-12-17 (IDSW 0, IDF1 0.941, HOTA 0.826, mIoU 0.864)
# minus a margin (0.03; IDSW + 1, kept at 0 where it measured 0)
expect:
  detection.mIoU: {min: 0.83}
  tracking.IDF1: {min: 0.91}
  tracking.IDSW: {max: 0}
  tracking.HOTA: {min: 0.79}
