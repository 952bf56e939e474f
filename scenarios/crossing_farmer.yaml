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
# regression gates with the shipped 4:3 detector (NMS box merging 0.6), the shipped encoder and
# deep SORT, measured 2026-12-17 (IDSW 0, IDF1 0.982, HOTA 0.764, mIoU 0.837)
# minus a margin (0.03; IDSW + 1, kept at 0 where it measured 0)
expect:
  detection.mIoU: {min: 0.80}
  tracking.IDF1: {min: 0.95}
  tracking.IDSW: {max: 0}
  tracking.HOTA: {min: 0.73}
