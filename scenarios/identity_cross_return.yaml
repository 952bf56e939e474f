description: Two look-alike farmers (one height, one outfit, both in hats; sleeves, rolled trousers and build differ) cross each other's path, turn and cross back.
seed: 47
duration: 20.0
tags: [identity]
transplanter: {speed: 0.3, start_pass: 8, start_along: 8.0}
actors:
  - kind: farmer
    height: 1.7
    hat: true
    looks: {shirt: [0.2, 0.45, 0.25], trousers: [0.35, 0.35, 0.38], skin: [0.63, 0.45, 0.32], sleeves: long, rolled: false}
    start: [12.0, 4.5]
    heading: -90
    script:
      - walk_to: [12.0, -3.5]
        speed: 0.8
      - turn_to: 90
      - walk_to: [12.0, 4.5]
        speed: 0.8
  - kind: farmer
    height: 1.7
    hat: true
    looks: {shirt: [0.2, 0.45, 0.25], trousers: [0.35, 0.35, 0.38], skin: [0.63, 0.45, 0.32], sleeves: short, rolled: true, build: 1.06}
    start: [14.5, -4.5]
    heading: 90
    script:
      - walk_to: [14.5, 3.5]
        speed: 0.8
      - turn_to: -90
      - walk_to: [14.5, -4.5]
        speed: 0.8
# regression gates with the shipped 4:3 detector (NMS box merging 0.6), the shipped encoder and
# deep SORT, measured 2026-12-17 (IDSW 1, IDF1 0.767, HOTA 0.636, mIoU 0.766)
# minus a margin (0.03; IDSW + 1, kept at 0 where it measured 0). Dressed alike that day,
# the scene got harder for deep SORT (IDSW 1 -> 3 with the same detector and encoder); the
# issue's goal (IDSW <= 1) is for the best variant: see the README's comparison
expect:
  detection.mIoU: {min: 0.73}
  tracking.IDF1: {min: 0.73}
  tracking.IDSW: {max: 2}
