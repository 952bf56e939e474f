description: A farmer walks straight toward the machine along its lane.
seed: 102
duration: 60.0
tags: [hazard, lane]
camera: {rate: 10}
transplanter: {speed: 0.7, start_pass: 8, start_along: 10.0}
actors:
  - kind: farmer
    height: 1.72
    hat: true
    start: [20.0, 0.0]
    heading: 180
    script:
      - walk_to: [-6.0, 0.0]
        speed: 0.8
