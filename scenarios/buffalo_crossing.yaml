description: A water buffalo wades slowly across the path 14 m ahead, then stops to graze.
seed: 21
duration: 16.0
tags: [ci]
transplanter: {speed: 0.6, start_pass: 8, start_along: 8.0}
actors:
  - kind: buffalo
    shoulder: 1.4
    start: [15.0, -7.0]
    heading: 80
    script:
      - walk_to: [16.0, 3.0]
        speed: 0.6
      - posture: graze
        for: 6.0
