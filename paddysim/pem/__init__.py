"""The perception error model (PEM): what deep SORT's tracks get wrong, fitted from
closed-loop runs, and a sampler that reproduces it from ground truth at simulator speed.

- :mod:`~paddysim.pem.runs` reads a run folder (``gt.jsonl``, ``det.txt``, ``tracks.txt``);
- :mod:`~paddysim.pem.match` matches boxes frame by frame (IoU, Hungarian);
- :mod:`~paddysim.pem.fit` turns the matches into the model's counts and rates;
- :mod:`~paddysim.pem.model` loads and checks a ``pem.json`` and answers look-ups;
- :mod:`~paddysim.pem.sampler` draws tracks-like observations for the env (``obs="pem"``);
- :mod:`~paddysim.pem.report` draws the model's curves.
"""
