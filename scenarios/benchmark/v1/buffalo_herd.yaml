description: A herd of three water buffaloes crosses the lane close together when the machine comes within 8 m of the leader, the two behind following it.
seed: 109
duration: 60.0
tags: [hazard, buffalo]
camera: {rate: 10}
transplanter: {speed: 0.7, start_pass: 8, start_along: 10.0}
actors:
  - kind: buffalo
    start: [16.0, -7.0]
    heading: 90
    script:
      - walk_to: [16.0, 9.0]
        speed: 0.8
        when: {distance_to_machine: {lt: 8}}
  - kind: buffalo
    start: [18.0, -9.5]
    heading: 90
    script:
      - follow: {actor: 1, distance: 3.0, speed: 0.85}
  - kind: buffalo
    start: [14.5, -11.0]
    heading: 90
    script:
      - follow: {actor: 2, distance: 3.0, speed: 0.85}
