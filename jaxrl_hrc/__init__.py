"""jaxrl-hrc: vectorized RL training engine for human-robot-collaboration research."""
import envs_mjx._xla_workarounds  # noqa: F401,E402  (XLA flags before JAX's backend starts)

__version__ = "0.1.0"
