"""paddysim: a PyBullet paddy field that scores the paper's perception stack automatically."""

__version__ = "0.1.0"

from paddysim import envs as envs  # noqa: E402  registers PaddyAvoid-v0 when gymnasium loads
