"""Pure, jittable JAX/MJX environments with a gymnax-style explicit-params API."""

from envs_mjx import (
    _xla_workarounds,  # noqa: F401  (must run before JAX's backend starts)
    spaces,
)
from envs_mjx.core import Environment
from envs_mjx.mountain_car import MountainCar
from envs_mjx.registry import make, register, registered
from envs_mjx.wrappers import AutoReset, DiscreteTorques

register("MountainCar2D", lambda **static: MountainCar(1, **static))
register("MountainCar3D", lambda **static: MountainCar(2, **static))
register("MountainCar4D", lambda **static: MountainCar(3, **static))

from envs_mjx.swimmer import make_swimmer  # noqa: E402

register("Swimmer", make_swimmer)
register("Swimmer3", lambda **static: make_swimmer(3, **static))
register("Swimmer6", lambda **static: make_swimmer(6, **static))

from envs_mjx.point_mass import PointMass1D  # noqa: E402

register("PointMass1D", PointMass1D)


def _ball_table(**static):
    from envs_mjx.ball_table import BallTable  # lazy: importing MJX is slow

    return BallTable(**static)


register("BallTable", _ball_table)
register(
    "Keepaway", lambda n_keepers=3, n_takers=2: __import__("envs_mjx.keepaway").keepaway.Keepaway(n_keepers, n_takers)
)

from envs_mjx import pixel  # noqa: E402

register("MobileRobot1D", pixel.MobileRobot1D)
register("MobileRobot2D", pixel.MobileRobot2D)
register("MobileRobot2DTwoTargets", pixel.MobileRobot2DTwoTargets)
register("MobileRobot2DLine", pixel.MobileRobot2DLine)

__all__ = ["Environment", "make", "register", "registered", "AutoReset", "DiscreteTorques", "spaces"]
