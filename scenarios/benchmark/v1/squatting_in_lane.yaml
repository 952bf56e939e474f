description: A farmer squats in the lane, stays squatting 9 s after the machine comes within 7 m, then stands and walks off to the left.
seed: 104
duration: 60.0
tags: [hazard, lane]
camera: {rate: 10}
transplanter: {speed: 0.7, start_pass: 8, start_along: 10.0}
actors:
  - kind: farmer
    height: 1.6
    hat: true
    start: [13.0, 0.2]
    heading: -90
    posture: squat
    script:
      - posture: squat
        for: 9.0
        when: {distance_to_machine: {lt: 7}}
      - walk_to: [13.0, 5.0]
        speed: 0.6
