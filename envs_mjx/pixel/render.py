"""A small JAX ray caster for scenes of axis-aligned boxes and vertical cylinders on a floor.

One ray per pixel from a fixed pinhole camera looking straight down (the S-RL Toolbox's
mobile-robot camera: pitch -90 degrees, 4.4 m above the arena, 60 degree field of view).
Each ray is intersected with every primitive; the nearest hit gives the pixel its flat
colour (top faces at full brightness, side faces at ``SIDE_SHADE``, so heights read in the
image); a ray that hits nothing sees the floor. The camera is static, so the rays are
compile-time constants and only the primitives' positions are traced: rendering is
jittable and vmappable, with no gathers of scene data. The hits of primitives that never move
(the walls) are constants too, computed once per camera (``static_box_hits``).

Image convention: column j grows with world x, row 0 is the largest world y (a map view).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

SIDE_SHADE = 0.75  # brightness of a box's or cylinder's vertical faces relative to its top


@dataclass(frozen=True)
class Camera:
    """A downward pinhole camera at ``(x, y, height)``; ``size`` x ``size`` pixels."""

    x: float
    y: float
    height: float = 4.4
    fov_deg: float = 60.0
    size: int = 64

    def ray_directions(self) -> np.ndarray:
        """float64[size * size, 3] un-normalised directions (dz = -1), row-major pixels."""
        half = np.tan(np.radians(self.fov_deg) / 2)
        centres = (np.arange(self.size) + 0.5) / self.size * 2 - 1  # -1 .. 1, pixel centres
        u = np.tile(centres, self.size) * half  # column -> +x
        v = -np.repeat(centres, self.size) * half  # row 0 -> +y
        return np.stack([u, v, -np.ones_like(u)], axis=-1)

    def pixel_of(self, x: float, y: float) -> tuple[int, int]:
        """(row, col) of the pixel that sees floor point ``(x, y)`` (for tests and docs)."""
        half = np.tan(np.radians(self.fov_deg) / 2) * self.height
        col = int(np.floor(((x - self.x) / half + 1) / 2 * self.size))
        row = int(np.floor((1 - (y - self.y) / half) / 2 * self.size))
        return row, col


def _box_hits(origin, dirs, lo, hi):
    """Nearest entry distance [R, B] (inf on a miss) and whether it is a top face [R, B]."""
    safe = jnp.where(dirs == 0, 1e-12, dirs)
    inv = 1.0 / safe[:, None, :]  # [R, 1, 3]
    t1 = (lo[None] - origin) * inv  # [R, B, 3]
    t2 = (hi[None] - origin) * inv
    t_min, t_max = jnp.minimum(t1, t2), jnp.maximum(t1, t2)
    t_near, t_far = jnp.max(t_min, axis=-1), jnp.min(t_max, axis=-1)
    hit = (t_near <= t_far) & (t_far > 0)
    top = t_min[..., 2] >= jnp.maximum(t_min[..., 0], t_min[..., 1])
    return jnp.where(hit, t_near, jnp.inf), top


def _cylinder_hits(origin, dirs, centre, radius, z0, z1):
    """Nearest entry distance [R, C] (inf on a miss) and whether it is the top cap [R, C].

    Rays point down (dz = -1) from above every cylinder, so a ray whose cap point lies
    inside the disc enters through the cap; otherwise it may enter through the side.
    """
    d = dirs[:, None, :2]  # [R, 1, 2]
    o = origin[:2] - centre[None]  # [1, C, 2]
    t_cap = origin[2] - z1[None]  # dz = -1: distance down to the cap's plane
    p = o + t_cap[..., None] * d
    cap = jnp.sum(p * p, -1) <= radius[None] ** 2
    a = jnp.sum(d * d, -1)
    b = 2 * jnp.sum(o * d, -1)
    c = jnp.sum(o * o, -1) - radius[None] ** 2
    disc = b * b - 4 * a * c
    t_side = (-b - jnp.sqrt(jnp.maximum(disc, 0.0))) / (2 * a)
    z = origin[2] - t_side
    side = (disc >= 0) & (z >= z0[None]) & (z <= z1[None]) & (t_side > 0)
    t = jnp.where(cap, t_cap, jnp.where(side, t_side, jnp.inf))
    return t, cap


@functools.lru_cache(maxsize=64)
def static_box_hits(camera: Camera, lo: tuple, hi: tuple) -> tuple[np.ndarray, np.ndarray]:
    """Hit distances [R, S] and top-face flags [R, S] of boxes that never move (``lo``, ``hi``:
    tuples of S (x, y, z) corners), computed once per camera: the camera is fixed, so these are
    constants of every render (the walls), and a step only casts rays at the moving primitives."""
    with jax.ensure_compile_time_eval():
        origin = jnp.asarray([camera.x, camera.y, camera.height], jnp.float32)
        dirs = jnp.asarray(camera.ray_directions(), jnp.float32)
        t, top = _box_hits(origin, dirs, jnp.asarray(lo, jnp.float32), jnp.asarray(hi, jnp.float32))
        return np.asarray(t), np.asarray(top)


def render(camera: Camera, boxes, cylinders, floor_colour, static_boxes=None) -> jnp.ndarray:
    """uint8[size, size, 3] image of the scene.

    ``boxes = (lo, hi, colour)`` with shapes [B, 3] each; ``cylinders = (centre [C, 2],
    radius [C], z0 [C], z1 [C], colour [C, 3])``; ``static_boxes = (lo, hi, colour)`` as NumPy
    arrays, boxes whose hits are precomputed (``static_box_hits``); colours are RGB in [0, 1];
    lengths in metres. Any group may be empty. Ties go to the earlier primitive (cylinders,
    then boxes, then static boxes).
    """
    origin = jnp.asarray([camera.x, camera.y, camera.height])
    dirs = jnp.asarray(camera.ray_directions(), origin.dtype)
    ts, tops, colours = [], [], []
    if cylinders[0].shape[0]:
        centre, radius, z0, z1, colour = cylinders
        t, top = _cylinder_hits(origin, dirs, centre, radius, z0, z1)
        ts, tops, colours = [t], [top], [jnp.asarray(colour)]
    if boxes[0].shape[0]:
        lo, hi, colour = boxes
        t, top = _box_hits(origin, dirs, jnp.asarray(lo), jnp.asarray(hi))
        ts, tops, colours = ts + [t], tops + [top], colours + [jnp.asarray(colour)]
    if static_boxes is not None and len(static_boxes[0]):
        lo, hi, colour = (np.asarray(a, np.float64) for a in static_boxes)
        t, top = static_box_hits(camera, tuple(map(tuple, lo)), tuple(map(tuple, hi)))
        ts, tops, colours = (
            ts + [jnp.asarray(t, origin.dtype)],
            tops + [jnp.asarray(top)],
            colours + [jnp.asarray(colour)],
        )
    floor = jnp.broadcast_to(jnp.asarray(floor_colour, origin.dtype), (dirs.shape[0], 3))
    if not ts:
        rgb = floor
    else:
        t = jnp.concatenate(ts, axis=1)  # [R, P]
        top = jnp.concatenate(tops, axis=1)
        colour = jnp.concatenate(colours, axis=0).astype(origin.dtype)  # [P, 3]
        first = jnp.argmin(t, axis=1)  # [R]
        one_hot = (jnp.arange(t.shape[1])[None] == first[:, None]) & jnp.isfinite(t)  # [R, P]
        shade = jnp.where(top, 1.0, SIDE_SHADE)
        weights = (one_hot * shade).astype(origin.dtype)  # [R, P]
        hit_any = jnp.any(one_hot, axis=1, keepdims=True)
        rgb = jnp.where(hit_any, weights @ colour, floor)
    image = jnp.round(jnp.clip(rgb, 0.0, 1.0) * 255).astype(jnp.uint8)
    return image.reshape(camera.size, camera.size, 3)
