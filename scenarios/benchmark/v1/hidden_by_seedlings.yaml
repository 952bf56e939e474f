description: A farmer bends among tall seedlings in the planted pass beside the lane, partly hidden by them, and steps into the lane when the machine comes within 5 m.
seed: 106
duration: 60.0
tags: [hazard, occlusion]
camera: {rate: 10}
field: {seedling_height: [0.45, 0.6]}
transplanter: {speed: 0.7, start_pass: 8, start_along: 10.0}
actors:
  - kind: farmer
    height: 1.55
    hat: true
    start: [13.0, -1.9]
    heading: 90
    posture: bend
    script:
      - walk_to: [13.0, 0.6]
        speed: 0.6
        when: {distance_to_machine: {lt: 5}}
      - pause: 3.0
      - walk_to: [13.0, 4.0]
        speed: 0.6
