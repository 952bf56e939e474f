# The randomised training family: one or two actors a member, each from a weighted template.
# Coordinates are [ahead, left] m from the machine's start; the machine drives ahead at
# 0.7 m/s. Every actor yields (it does not walk into the machine). The draws, in document
# order from numpy.random.default_rng(seed), are the ones paddysim.envs.family made when the
# family was Python code: the shipped policies' and perception-error-model figures hold.
# docs/scenario_families.md explains every key.
description: randomised encounters (one or two farmers or buffaloes a member)
duration: 60.0
transplanter: {speed: 0.7, start_pass: 8, start_along: 6.0}
family:
  # a seed s is held out when s % 5 == 0, a training seed otherwise
  modulo: 5
  splits: {train: [1, 2, 3, 4], heldout: [0]}
  templates:
    head_on:  # a farmer walks towards the machine along its lane and past it
      vary:
        x: {uniform: [10.0, 18.0]}   # m ahead
        y: {normal: [0.0, 0.3]}      # m left of the lane's centre
      kind: farmer
      start: [{var: x}, {var: y}]
      heading: 180.0
      script:
        - pause: {uniform: [0.0, 6.0]}
        - walk_to: [{uniform: [-6.0, -3.0]}, {normal: [{var: y}, 0.2]}]
          speed: {uniform: [0.5, 1.0]}
      yield: true
    crossing:  # a farmer crosses the lane, after an optional pause
      vary:
        x: {uniform: [5.0, 16.0]}
        s: {side: 1.0}               # +1: starts on the left, -1: on the right
      kind: farmer
      start: [{var: x}, {uniform: [4.0, 7.0], times: {var: s}}]
      heading: {var: s, times: -90.0}
      script:
        - pause: {uniform: [0.0, 8.0]}
        - walk_to: [{normal: [{var: x}, 1.0]}, {uniform: [4.0, 7.0], times: {var: s, times: -1}}]
          speed: {uniform: [0.6, 1.1]}
      yield: true
    worker:  # a farmer squats or bends in the lane for a while, then walks out of it
      vary:
        x: {uniform: [6.0, 16.0]}
        s: {side: 1.0}               # the side it walks out to
        posture: {choice: [squat, bend]}
      kind: farmer
      start: [{var: x}, {normal: [0.0, 0.4]}]
      heading: {var: s, times: 90.0}
      posture: {var: posture}
      script:
        - posture: {var: posture}
          for: {uniform: [3.0, 12.0]}
        - walk_to: [{normal: [{var: x}, 0.5]}, {uniform: [3.0, 5.0], times: {var: s}}]
          speed: {uniform: [0.5, 0.9]}
      yield: true
    buffalo_crossing:  # a water buffalo crosses the lane
      vary:
        x: {uniform: [8.0, 18.0]}
        s: {side: 1.0}
      kind: buffalo
      start: [{var: x}, {uniform: [5.0, 8.0], times: {var: s}}]
      heading: {var: s, times: -90.0}
      script:
        - pause: {uniform: [0.0, 6.0]}
        - walk_to: [{normal: [{var: x}, 1.0]}, {uniform: [5.0, 8.0], times: {var: s, times: -1}}]
          speed: {uniform: [0.4, 0.8]}
      yield: true
    grazing:  # a buffalo grazes beside the lane
      kind: buffalo
      start: [{uniform: [6.0, 18.0]}, {side: {uniform: [2.8, 5.0]}}]
      heading: {uniform: [0.0, 360.0]}
      posture: graze
      script:
        - posture: graze
          for: 600.0
      yield: true
actors:
  repeat: {choice: [1, 2], weights: [0.6, 0.4]}
  each:
    template:
      choice: [head_on, crossing, worker, buffalo_crossing, grazing]
      weights: [0.3, 0.25, 0.2, 0.15, 0.1]
