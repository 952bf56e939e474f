"""Learned avoidance policies (stable-baselines3, the optional extra ``paddysim[rl]``):
:mod:`~paddysim.rl.train` trains and checkpoints, :mod:`~paddysim.rl.saved` loads a saved
policy safely (weights only) and wraps it as a :class:`paddysim.envs.policies.Policy`."""
