"""paddysim: a PyBullet paddy field that scores the paper's perception stack automatically."""

__version__ = "0.1.0"

from paddysim import envs as envs  # noqa: E402  registers paddysim/PaddyAvoid-v0 (gymnasium only)
