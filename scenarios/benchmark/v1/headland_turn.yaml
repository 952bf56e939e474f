description: The machine reaches the end of its pass 9 m ahead and turns left on the headland onto the next pass; one farmer stands in the turn for the first 14 s and then walks off to the right, another walks across the headland ahead of the machine.
seed: 110
duration: 60.0
tags: [hazard, headland]
camera: {rate: 10}
transplanter: {speed: 0.6, start_pass: 8, start_along: 41.0}
actors:
  - kind: farmer
    height: 1.65
    hat: true
    start: [10.0, 1.0]
    heading: 180
    script:
      - pause: 14.0
      - walk_to: [10.0, -6.0]
        speed: 0.8
  - kind: farmer
    height: 1.7
    hat: false
    start: [11.8, -6.0]
    heading: 60
    script:
      - walk_to: [20.0, 6.0]
        speed: 0.6
        when: {distance_to_machine: {lt: 9}}
