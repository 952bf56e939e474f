description: The machine drives through an empty field; there is nothing to detect.
seed: 61
duration: 8.0
tags: [ci]
transplanter: {speed: 0.7, start_pass: 8, start_along: 8.0}
expect:
  tracking.num_tracker_ids: {max: 0}  # nothing to detect: no confirmed track
  tracking.FP: {max: 0}
