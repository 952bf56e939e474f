description: The crossing of crossing_farmer in haze. The far field fades toward a pale haze colour (extinction 0.03 per metre), the near field keeps its colours.
seed: 7
duration: 12.0
tags: [conditions]
camera: {rate: 10}
transplanter: {speed: 0.7, start_pass: 8, start_along: 10.0}
# the look: a preset of paddysim.sensors.conditions; keys beside it replace the preset's
conditions: {preset: haze}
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
# on this file (mIoU 0.848, IDF1 0.988, HOTA 0.787, IDSW 0) minus a margin (0.03; IDSW kept at 0)
expect:
  detection.mIoU: {min: 0.81}
  tracking.IDF1: {min: 0.95}
  tracking.IDSW: {max: 0}
  tracking.HOTA: {min: 0.75}
