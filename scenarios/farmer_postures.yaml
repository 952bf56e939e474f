description: A farmer beside the path stands, turns (side, front, back), squats and bends to transplant (the paper's Fig. 9 a-e).
seed: 5
duration: 20.0
transplanter: {speed: 0.25, start_pass: 8, start_along: 8.0}
actors:
  - kind: farmer
    height: 1.6
    hat: true
    start: [11.0, 1.8]
    heading: -90
    script:
      - pause: 2.5
      - turn_to: 180
        for: 2.0
      - turn_to: 90
        for: 2.5
      - posture: squat
        for: 4.0
      - posture: stand
        for: 1.5
      - posture: bend
        for: 5.0
      - posture: stand
        for: 2.0
