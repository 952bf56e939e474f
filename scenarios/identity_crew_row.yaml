description: A crew of three farmers of one height, all in hats, works along a row ahead, bending and moving together.
seed: 41
duration: 16.0
tags: [identity]
transplanter: {speed: 0.3, start_pass: 8, start_along: 8.0}
actors:
  - kind: farmer
    height: 1.68
    hat: true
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
    start: [13.0, -6.0]
    heading: 90
    script:
      - walk_to: [13.0, -2.5]
        speed: 0.4
      - posture: bend
        for: 3.0
      - walk_to: [13.0, 0.0]
        speed: 0.4
