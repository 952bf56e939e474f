description: Hazard-free. A water buffalo grazes 6 m right of the lane; any stop is needless.
seed: 122
duration: 60.0
tags: [hazard_free]
camera: {rate: 10}
transplanter: {speed: 0.7, start_pass: 8, start_along: 10.0}
actors:
  - kind: buffalo
    start: [18.0, -6.0]
    heading: 20
    posture: graze
    script:
      - posture: graze
        for: 120.0
