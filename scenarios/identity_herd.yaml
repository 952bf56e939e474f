description: A herd of three water buffaloes of one coat (socks and horns differ) crosses ahead of the machine close together, the two behind following the leader.
seed: 43
duration: 16.0
tags: [identity]
transplanter: {speed: 0.4, start_pass: 8, start_along: 8.0}
actors:
  - kind: buffalo
    start: [15.0, -9.0]
    heading: 90
    looks: {hide: [0.2, 0.2, 0.21], socks: true, horns: 1.0}
    script:
      - walk_to: [15.0, 8.0]
        speed: 0.8
  - kind: buffalo
    start: [17.0, -11.5]
    heading: 90
    looks: {hide: [0.2, 0.2, 0.21], socks: false, horns: 1.2}
    script:
      - follow: {actor: 1, distance: 3.0, speed: 0.85}
  - kind: buffalo
    start: [13.5, -13.0]
    heading: 90
    looks: {hide: [0.2, 0.2, 0.21], socks: true, horns: 0.85}
    script:
      - follow: {actor: 2, distance: 3.0, speed: 0.85}
# regression gates with the shipped 4:3 detector (NMS box merging 0.6), the shipped encoder and
# deep SORT, measured 2026-12-17 (IDSW 0, IDF1 1.000, HOTA 0.839, mIoU 0.930)
# minus a margin (0.03; IDSW + 1, kept at 0 where it measured 0)
expect:
  detection.mIoU: {min: 0.90}
  tracking.IDF1: {min: 0.97}
  tracking.IDSW: {max: 0}
