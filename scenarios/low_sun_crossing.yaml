description: The crossing of crossing_farmer at dawn, a low sun ahead-left (8.6 degrees up) lights it warm, casts long shadows across the lane and glints on the water ahead.
seed: 7
duration: 12.0
tags: [conditions]
camera: {rate: 10}
transplanter: {speed: 0.7, start_pass: 8, start_along: 10.0}
# the look: a preset of paddysim.sensors.conditions; keys beside it replace the preset's
conditions: {preset: low_sun}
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
# regression gates with the shipped 4:3 detector, the shipped encoder and deep SORT, measured
# on this file (mIoU 0.729, recall 0.964, IDSW 0; precision 0.529, IDF1 0.675, HOTA 0.503)
# minus a margin (0.03; IDSW kept at 0). Precision and the figures it moves (MOTA, IDF1,
# HOTA) are not gated: most false positives are "water buffalo" boxes on the sun's glare,
# near the score threshold, and a few grey levels of glare swing them by 0.1 or more.
expect:
  detection.mIoU: {min: 0.70}
  detection.recall: {min: 0.93}
  tracking.IDSW: {max: 0}
