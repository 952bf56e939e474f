"""Hazard measurements of a perception stack in the simulated field: the detection-area
map ahead of the machine (:mod:`paddysim.hazard.detection_area`) and the hazard benchmark
(:mod:`paddysim.hazard.benchmark`)."""
