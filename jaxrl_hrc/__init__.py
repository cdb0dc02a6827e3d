"""jaxrl-hrc: vectorized RL training engine for human-robot-collaboration research."""
__version__ = "0.1.0"
