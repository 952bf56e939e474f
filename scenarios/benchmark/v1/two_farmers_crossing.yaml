description: Two farmers cross the lane from opposite sides, 1.5 m apart, one as the near-side crossing (2.5 m right, 0.9 m/s, within 3 m), the other as the far-side one (5 m left, 1.2 m/s, within 5.5 m).
seed: 108
duration: 60.0
tags: [hazard, crossing]
camera: {rate: 10}
transplanter: {speed: 0.7, start_pass: 8, start_along: 10.0}
actors:
  - kind: farmer
    height: 1.65
    hat: true
    start: [14.0, -2.5]
    heading: 90
    script:
      - walk_to: [14.0, 4.5]
        speed: 0.9
        when: {distance_to_machine: {lt: 3}}
  - kind: farmer
    height: 1.75
    hat: false
    start: [15.5, 5.0]
    heading: -90
    script:
      - walk_to: [15.5, -4.0]
        speed: 1.2
        when: {distance_to_machine: {lt: 5.5}}
