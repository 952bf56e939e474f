"""paddysim: a PyBullet paddy field that scores the paper's perception stack automatically."""

__version__ = "0.1.0"
