"""The mobile-robot scene as render primitives: floor, walls, car, targets (metres, RGB).

Geometry and colours follow the S-RL Toolbox's URDFs where they give them: walls are boxes
4 x 0.1 x 0.1 m centred on the floor (z in [-0.05, 0.05]), red at y = 0, green at y = 4,
blue at x = 0 and black (the URDF's default) at x = 4; the line target is a yellow band
0.5 m wide across the arena, its top 5 mm above the floor. Where the toolbox uses meshes we
use primitives of the same footprint: the car (a racecar mesh) is a dark grey box of the
toolbox's collision size, 0.65 x 0.2 m, 0.2 m high; a button target is a cylinder of radius
0.2 m (the radius of the button base's inertia) and 0.1 m high, yellow, and red for the second of
two targets (the paper's "yellow/red cylinders"). The floor is plain light grey (the
toolbox's plane has a faint checker texture, left out).
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from envs_mjx.pixel.render import Camera, render

ARENA = 4.0  # metres, side of the square arena
ROBOT_SIZE = (0.65, 0.2, 0.2)  # x, y, z extent of the car
TARGET_RADIUS, TARGET_HEIGHT = 0.2, 0.1
LINE_WIDTH, LINE_TOP = 0.5, 0.005
WALL = 0.1  # wall thickness and height

FLOOR = (0.85, 0.85, 0.85)
ROBOT = (0.25, 0.25, 0.25)
YELLOW, RED_TARGET = (1.0, 1.0, 0.0), (1.0, 0.0, 0.0)
WALL_RED, WALL_GREEN, WALL_BLUE, WALL_BLACK = (0.8, 0.0, 0.0), (0.0, 0.8, 0.0), (0.0, 0.0, 0.8), (0.0, 0.0, 0.0)


def camera(n_dims: int, size: int) -> Camera:
    """The toolbox's fixed camera: above (2, 2) for the 2D tasks, above (2, 0) for 1D."""
    return Camera(x=ARENA / 2, y=ARENA / 2 if n_dims == 2 else 0.0, size=size)


def walls(n_dims: int):
    """(lo [W, 3], hi [W, 3], colour [W, 3]) of the static walls (1D: the y = 0 wall only)."""
    h, a = WALL / 2, ARENA
    spec = [((0, -h, -h), (a, h, h), WALL_RED)]
    if n_dims == 2:
        spec += [
            ((a - h, 0, -h), (a + h, a, h), WALL_BLACK),
            ((0, a - h, -h), (a, a + h, h), WALL_GREEN),
            ((-h, 0, -h), (h, a, h), WALL_BLUE),
        ]
    lo, hi, colour = (np.array([s[i] for s in spec], np.float64) for i in range(3))
    return lo, hi, colour


def render_mobile_robot(cam: Camera, task: str, pos, targets):
    """uint8[size, size, 3] view of the car at ``pos`` [d] and ``targets`` [n, 2]."""
    dtype = pos.dtype
    n_dims = pos.shape[0]
    xy = pos if n_dims == 2 else jnp.stack([pos[0], jnp.zeros((), dtype)])
    half = jnp.asarray(ROBOT_SIZE[:2], dtype) / 2
    robot_lo = jnp.concatenate([xy - half, jnp.zeros((1,), dtype)])
    robot_hi = jnp.concatenate([xy + half, jnp.full((1,), ROBOT_SIZE[2], dtype)])
    lo, hi, colour = [robot_lo[None]], [robot_hi[None]], [np.array([ROBOT])]
    if task == "line":
        x = targets[0, 0]
        lo.append(jnp.stack([x - LINE_WIDTH / 2, jnp.zeros((), dtype), jnp.full((), LINE_TOP - WALL, dtype)])[None])
        hi.append(jnp.stack([x + LINE_WIDTH / 2, jnp.full((), ARENA, dtype), jnp.full((), LINE_TOP, dtype)])[None])
        colour.append(np.array([YELLOW]))
        cylinders = _no_cylinders(dtype)
    else:
        n = targets.shape[0]
        cylinders = (
            targets,
            jnp.full((n,), TARGET_RADIUS, dtype),
            jnp.zeros((n,), dtype),
            jnp.full((n,), TARGET_HEIGHT, dtype),
            np.array([YELLOW, RED_TARGET][:n]),
        )
    boxes = (jnp.concatenate(lo), jnp.concatenate(hi), np.concatenate(colour))
    return render(cam, boxes, cylinders, FLOOR, static_boxes=walls(n_dims))


def _no_cylinders(dtype):
    empty = jnp.zeros((0,), dtype)
    return jnp.zeros((0, 2), dtype), empty, empty, empty, np.zeros((0, 3))
