"""Pixel environments: the S-RL study's mobile-robot tasks, rendered with a small JAX ray caster."""

from envs_mjx.pixel.mobile_robot import (
    MobileRobot,
    MobileRobot1D,
    MobileRobot2D,
    MobileRobot2DLine,
    MobileRobot2DTwoTargets,
    MobileRobotParams,
    MobileRobotState,
)
from envs_mjx.pixel.render import Camera, render
from envs_mjx.pixel.spaces import ImageBox

__all__ = [
    "Camera",
    "ImageBox",
    "MobileRobot",
    "MobileRobot1D",
    "MobileRobot2D",
    "MobileRobot2DLine",
    "MobileRobot2DTwoTargets",
    "MobileRobotParams",
    "MobileRobotState",
    "render",
]
