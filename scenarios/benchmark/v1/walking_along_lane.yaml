description: A farmer walks ahead in the lane, away from the machine and slower than it, its back to the camera.
seed: 103
duration: 60.0
tags: [hazard, lane]
camera: {rate: 10}
transplanter: {speed: 0.7, start_pass: 8, start_along: 10.0}
actors:
  - kind: farmer
    height: 1.6
    hat: true
    start: [9.0, 0.2]
    heading: 0
    script:
      - walk_to: [45.0, 0.2]
        speed: 0.3
