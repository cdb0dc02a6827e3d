"""Pure, jittable JAX/MJX environments with a gymnax-style explicit-params API."""
from envs_mjx.core import Environment
from envs_mjx.registry import make, register, registered
from envs_mjx.wrappers import AutoReset, DiscreteTorques
from envs_mjx import spaces
from envs_mjx.mountain_car import MountainCar

register("MountainCar2D", lambda: MountainCar(1))
register("MountainCar3D", lambda: MountainCar(2))
register("MountainCar4D", lambda: MountainCar(3))

__all__ = ["Environment", "make", "register", "registered", "AutoReset", "DiscreteTorques", "spaces"]
