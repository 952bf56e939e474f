description: The near-side crossing at 0.7 m/s under a heavy overcast sky, flat grey light, no shadows and low contrast.
seed: 101
duration: 60.0
tags: [hazard, condition]
camera: {rate: 10}
transplanter: {speed: 0.7, start_pass: 8, start_along: 10.0}
actors:
  - kind: farmer
    height: 1.65
    hat: true
    start: [14.0, -2.5]
    heading: 90
    script:
      # starts when its distance to the machine's footprint (m) falls below 3: the same
      # geometry at every machine speed; a machine that does not brake meets it at 0.7 and
      # 1.0 m/s, and at 0.4 m/s arrives after it has crossed
      - walk_to: [14.0, 4.0]
        speed: 0.9
        when: {distance_to_machine: {lt: 3}}
      - pause: 2.0
conditions: {preset: overcast}
