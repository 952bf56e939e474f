description: A crew of three look-alike farmers (one height, one outfit, all in hats; only sleeves, rolled trousers and build differ) works along a row ahead, bending and moving together.
seed: 41
duration: 16.0
tags: [identity]
transplanter: {speed: 0.3, start_pass: 8, start_along: 8.0}
actors:
  - kind: farmer
    height: 1.68
    hat: true
    looks: {shirt: [0.85, 0.85, 0.82], trousers: [0.15, 0.25, 0.55], skin: [0.76, 0.57, 0.42], sleeves: long, rolled: true, build: 1.0}
    start: [13.0, -3.0]
    heading: 90
    script:
      - walk_to: [13.0, 0.5]
        speed: 0.4
      - posture: bend
        for: 3.0
      - walk_to: [13.0, 3.0]
        speed: 0.4
  - kind: farmer
    height: 1.68
    hat: true
    looks: {shirt: [0.85, 0.85, 0.82], trousers: [0.15, 0.25, 0.55], skin: [0.76, 0.57, 0.42], sleeves: short, rolled: false, build: 1.08}
    start: [13.0, -4.5]
    heading: 90
    script:
      - walk_to: [13.0, -1.0]
        speed: 0.4
      - posture: bend
        for: 3.0
      - walk_to: [13.0, 1.5]
        speed: 0.4
  - kind: farmer
    height: 1.68
    hat: true
    looks: {shirt: [0.85, 0.85, 0.82], trousers: [0.15, 0.25, 0.55], skin: [0.76, 0.57, 0.42], sleeves: long, rolled: false, build: 0.93}
    start: [13.0, -6.0]
    heading: 90
    script:
      - walk_to: [13.0, -2.5]
        speed: 0.4
      - posture: bend
        for: 3.0
      - walk_to: [13.0, 0.0]
        speed: 0.4
# regression gates with the shipped 4:3 detector (NMS box merging 0.6), the shipped encoder and
# deep SORT, measured 2026-12-17 (IDSW 0, IDF1 0.965, HOTA 0.738, mIoU 0.830)
# minus a margin (0.03; IDSW + 1, kept at 0 where it measured 0)
expect:
  detection.mIoU: {min: 0.79}
  tracking.IDF1: {min: 0.93}
  tracking.IDSW: {max: 0}
