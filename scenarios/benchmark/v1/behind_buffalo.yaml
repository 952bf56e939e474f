description: A farmer stands hidden behind a grazing water buffalo right of the lane and steps out across the lane when the machine comes within 4.4 m.
seed: 107
duration: 60.0
tags: [hazard, occlusion]
camera: {rate: 10}
transplanter: {speed: 0.7, start_pass: 8, start_along: 10.0}
actors:
  - kind: buffalo
    start: [12.0, -3.2]
    heading: 0
    posture: graze
    script:
      - posture: graze
        for: 120.0
  - kind: farmer
    height: 1.6
    hat: true
    start: [13.6, -4.0]
    heading: 90
    script:
      - walk_to: [13.6, 4.0]
        speed: 1.0
        when: {distance_to_machine: {lt: 4.4}}
