description: A farmer waits beside the lane and wades across once the machine comes within 6 m of it, at whatever speed the machine drives.
seed: 11
duration: 20.0
tags: [triggers]
camera: {rate: 10}
transplanter: {speed: 0.7, start_pass: 8, start_along: 10.0}
actors:
  - kind: farmer
    height: 1.65
    hat: true
    start: [14.0, -4.0]
    heading: 90
    script:
      - walk_to: [14.0, 4.0]
        speed: 0.9
        # starts when its distance to the machine's footprint (m) falls below 6
        when: {distance_to_machine: {lt: 6}}
      - pause: 2.0
