description: Hazard-free. One farmer bends to transplant 5 m left of the lane, another walks along a row 4.5 m to the right; neither comes near it, so any stop is needless.
seed: 121
duration: 60.0
tags: [hazard_free]
camera: {rate: 10}
transplanter: {speed: 0.7, start_pass: 8, start_along: 10.0}
actors:
  - kind: farmer
    height: 1.6
    hat: true
    start: [16.0, 5.0]
    heading: -90
    posture: bend
    script:
      - posture: bend
        for: 120.0
  - kind: farmer
    height: 1.7
    hat: false
    start: [6.0, -4.5]
    heading: 0
    script:
      - walk_to: [40.0, -4.5]
        speed: 0.5
