description: Three farmers work 25-40 m away, walking, bending and wandering.
seed: 41
duration: 12.0
transplanter: {speed: 0.7, start_pass: 8, start_along: 4.0}
actors:
  - kind: farmer
    start: [28.0, 4.0]
    heading: -90
    script:
      - walk_to: [28.0, -6.0]
        speed: 0.8
  - kind: farmer
    start: [33.0, -3.0]
    posture: bend
    script:
      - posture: bend
        for: 8.0
      - walk_to: [34.0, 0.0]
        speed: 0.6
  - kind: farmer
    start: [38.0, 6.0]
    script:
      - wander: {radius: 3.0, for: 12.0, speed: 0.6}
