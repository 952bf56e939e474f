description: A farmer bends to transplant in the lane, keeps working 9 s after the machine comes within 7 m, then walks off to the right.
seed: 105
duration: 60.0
tags: [hazard, lane]
camera: {rate: 10}
transplanter: {speed: 0.7, start_pass: 8, start_along: 10.0}
actors:
  - kind: farmer
    height: 1.7
    hat: false
    start: [13.0, -0.3]
    heading: 90
    posture: bend
    script:
      - posture: bend
        for: 9.0
        when: {distance_to_machine: {lt: 7}}
      - walk_to: [13.0, -5.0]
        speed: 0.6
