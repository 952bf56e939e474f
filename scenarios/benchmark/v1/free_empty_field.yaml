description: Hazard-free. The machine drives through an empty field; any stop is needless.
seed: 120
duration: 60.0
tags: [hazard_free]
camera: {rate: 10}
transplanter: {speed: 0.7, start_pass: 8, start_along: 10.0}
