"""Tile coding (CMAC) as in Sutton's tiles3, jittable and vmappable.

Curran et al. 2016 §2.1 eq. 1: Q(s, a) = Σ_i θ(i) φ(i) over binary tile features; García et al. §4.1
(tilings overlaid, offset from each other) and §7.3 (one-dimensional tilings per state
variable, 32 tilings offset by 1/32 of the tile width).

Coordinates (tiles3 exactly): with T = n_tilings and the input scaled so one tile is one
unit, f_i = (x_i - low_i) / (high_i - low_i) * tiles_per_dim_i, the coordinate of tiling
t in dimension i is  c_{t,i} = floor((floor(f_i T) + t (2i + 1)) / T)  (asymmetric
displacement 1, 3, 5, ...). Inputs are clipped to [low, high] first, so f_i is in
[0, tiles_per_dim_i] and every index is in range (values outside the box share the edge
tiles).

Indices: each tiling (and, for 1-D tilings, each variable × tiling) owns its own block of
the flat weight table, so the T active tiles of a state never collide with each other.
- dense: the displacement only relabels whole tiles, c_{t,i} = k_{t,i} + d_{t,i} with
  k_{t,i} = floor(t (2i+1) / T) and d_{t,i} in 0 .. tiles_per_dim_i (inclusive), so a
  block holds prod_i (tiles_per_dim_i + 1) tiles and d is its mixed-radix index.
- hashed (``table_size`` given, or the dense table would exceed ``max_dense`` features):
  slot = MurmurHash3_x86_32(c_{t,0..n-1} as 32-bit words, seed = block number)
  mod table_size. ``hash_collision_rate`` measures how often distinct tiles share a slot.
- shared (``shared=True``, needs ``table_size``): every tiling of every group hashes into ONE
  table of ``table_size`` slots (the same hash, seeded by the block number so tilings differ),
  the layout of Sutton's tiles2 ``tiles(..., memory_size, ...)`` that Curran et al.'s code calls
  with 128,000 slots per learner. Tiles of different tilings may then collide.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np


def _as_tuple(v, n, typ):
    v = np.broadcast_to(np.asarray(v), (n,))
    return tuple(typ(e) for e in v.tolist())


@dataclass(frozen=True)
class TileCoder:
    """Tile coder over the box [low, high] (hashable, so it can be a static argument).

    ``tiles_per_dim`` (int or per-dim ints): tiles across the box per tiling;
    ``n_tilings`` T; ``table_size``: hashed slots per tiling block (None: dense if it
    fits in ``max_dense`` features); ``one_dimensional``: one group of T 1-D tilings per
    state variable (García et al. §7.3) instead of T tilings of the full space; ``shared``:
    all tilings hash into one table of ``table_size`` slots (module docstring).
    """

    low: tuple
    high: tuple
    tiles_per_dim: tuple
    n_tilings: int
    table_size: int | None = None
    one_dimensional: bool = False
    max_dense: int = 2**22
    shared: bool = False

    def __init__(
        self,
        low,
        high,
        tiles_per_dim,
        n_tilings,
        table_size=None,
        one_dimensional=False,
        max_dense=2**22,
        shared=False,
    ):
        n = int(np.size(low)) if np.ndim(low) else int(np.size(high))
        set_ = lambda k, v: object.__setattr__(self, k, v)
        set_("low", _as_tuple(low, n, float))
        set_("high", _as_tuple(high, n, float))
        set_("tiles_per_dim", _as_tuple(tiles_per_dim, n, int))
        set_("n_tilings", int(n_tilings))
        set_("table_size", None if table_size in (None, 0) else int(table_size))
        set_("one_dimensional", bool(one_dimensional))
        set_("max_dense", int(max_dense))
        set_("shared", bool(shared))
        lo, hi = np.asarray(self.low), np.asarray(self.high)
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi > lo)):
            raise ValueError(f"TileCoder needs finite low < high, got low={self.low}, high={self.high}")
        if min(self.tiles_per_dim) < 1 or self.n_tilings < 1:
            raise ValueError("tiles_per_dim and n_tilings must be >= 1")
        if self.table_size is not None and self.table_size < 1:
            raise ValueError(f"table_size must be >= 1 or None, got {self.table_size}")
        if self.shared and self.table_size is None:
            raise ValueError("a shared table (shared=True) needs table_size")

    # ---- static layout -------------------------------------------------------------
    @property
    def n_dims(self) -> int:
        return len(self.low)

    @property
    def groups(self) -> tuple:
        """Dimensions tiled together: all of them, or one group per variable (1-D)."""
        if self.one_dimensional:
            return tuple((i,) for i in range(self.n_dims))
        return (tuple(range(self.n_dims)),)

    @property
    def n_active(self) -> int:
        """Active tiles per input: T, or n_dims * T for 1-D tilings."""
        return len(self.groups) * self.n_tilings

    def _dense_block(self, group) -> int:
        return math.prod(self.tiles_per_dim[i] + 1 for i in group)

    @property
    def hashed(self) -> bool:
        if self.table_size is not None:
            return True
        return self.n_tilings * sum(self._dense_block(g) for g in self.groups) > self.max_dense

    @property
    def slots_per_block(self) -> tuple:
        """Table entries owned by each group's tilings (one entry per group)."""
        if not self.hashed:
            return tuple(self._dense_block(g) for g in self.groups)
        size = self.table_size
        if size is None:  # dense would not fit: largest power of two that does
            size = 2 ** int(math.log2(self.max_dense // self.n_active))
        return (size,) * len(self.groups)

    @property
    def n_features(self) -> int:
        """Size of the flat weight table that ``active_tiles`` indexes."""
        if self.shared:
            return self.table_size
        return self.n_tilings * sum(self.slots_per_block)

    # ---- traced computations ---------------------------------------------------------
    def _scaled(self, x):
        """floor(f_i * T) as int32[n_dims], after clipping x to [low, high]."""
        x = jnp.asarray(x)
        dtype = x.dtype if jnp.issubdtype(x.dtype, jnp.floating) else jnp.zeros(()).dtype
        x = x.astype(dtype)
        low, high = jnp.asarray(self.low, dtype), jnp.asarray(self.high, dtype)
        tiles = jnp.asarray(self.tiles_per_dim, dtype)
        f = (jnp.clip(x, low, high) - low) / (high - low) * tiles
        return jnp.floor(f * self.n_tilings).astype(jnp.int32)

    def _displacement(self):
        """t * (2j + 1) as int[T, n_dims], j = the dim's position within its group."""
        pos = np.zeros(self.n_dims, np.int64)
        for g in self.groups:
            pos[list(g)] = np.arange(len(g))
        return np.arange(self.n_tilings)[:, None] * (2 * pos[None, :] + 1)

    def coordinates(self, x):
        """tiles3 coordinates int32[T, n_dims] of ``x`` [n_dims], before hashing.

        For 1-D tilings column i is the coordinate from variable i's own 1-D coder
        (displacement 1, i.e. offsets of 1/T tile).
        """
        q = self._scaled(x)
        return (q[None, :] + jnp.asarray(self._displacement(), jnp.int32)) // self.n_tilings

    def active_tiles(self, x):
        """Indices int32[n_active] into a table of ``n_features`` (group-major, then tiling)."""
        coords = self.coordinates(x)
        out = [self._tile_index([coords[..., i] for i in group], gi) for gi, group in enumerate(self.groups)]
        return jnp.concatenate(out) if len(out) > 1 else out[0]

    def group_tiles(self, columns, gi: int = 0, width: int | None = None):
        """Indices int32[..., T] of group ``gi``'s tilings from its variables' ``columns``
        (one array [...] per variable, any common shape): a batch of states without a
        trailing n_dims axis, for kernels. ``coordinates`` per column: the same formula,
        but a compiler may round f_i T differently at a tile edge (scalar vs vector
        constants), so a state on an edge can land in the neighbouring tile. ``width``
        (>= T, default T): lanes of the tiling axis, for kernels whose shapes are powers of
        two; lanes t >= T hold no tile (the caller masks them)."""
        group = self.groups[gi]
        T = self.n_tilings
        first = jnp.asarray(columns[0])
        dtype = first.dtype if jnp.issubdtype(first.dtype, jnp.floating) else jnp.zeros(()).dtype
        t = jax.lax.broadcasted_iota(jnp.int32, first.shape + (width or T,), first.ndim)
        coords = []
        for j, (i, x) in enumerate(zip(group, columns)):
            lo, hi = np.asarray(self.low[i], dtype), np.asarray(self.high[i], dtype)
            f = (jnp.clip(jnp.asarray(x, dtype), lo, hi) - lo) / (hi - lo) * np.asarray(self.tiles_per_dim[i], dtype)
            q = jnp.floor(f * np.asarray(T, dtype)).astype(jnp.int32)  # floor(f_i T)
            coords.append((q[..., None] + t * (2 * j + 1)) // T)
        return self._tile_index(coords, gi, in_kernel=True)

    def _tile_index(self, coords, gi: int, in_kernel: bool = False):
        """Flat table indices int32[..., T] of group ``gi`` from its coordinates (one
        int32[..., T] per variable of the group): hashed or dense, plus the group's offset.

        The tiling index t runs along the last axis. Everything that depends on t alone is a
        NumPy constant: traced from an iota it is recomputed at every step inside a loop (XLA
        does not hoist it), a few kernels of its own per step on a GPU. ``in_kernel``: t from
        an iota instead, since a Pallas kernel cannot capture array constants."""
        group = self.groups[gi]
        size = self.slots_per_block[gi]
        T = self.n_tilings
        if in_kernel:
            block = jax.lax.broadcasted_iota(jnp.int32, jnp.shape(coords[0]), len(jnp.shape(coords[0])) - 1)
        else:
            block = np.arange(T, dtype=np.int64)
        if self.hashed:
            seeds = (gi * T + block).astype(np.uint32)
            local = murmur3_32_words([c.astype(jnp.uint32) for c in coords], seeds) % jnp.uint32(size)
            local = local.astype(jnp.int32)
        else:
            local, stride = jnp.zeros(jnp.shape(coords[0]), jnp.int32), 1
            for j, (i, c) in enumerate(zip(group, coords)):  # mixed radix, first dim fastest
                k = ((block * (2 * j + 1)) // T).astype(np.int32)  # k_{t,i}: d = c - k_{t,i}
                local = local + (c - k) * stride
                stride *= self.tiles_per_dim[i] + 1
        if self.shared:  # one table for every block: the hash alone places the tile
            return local
        start = T * sum(self.slots_per_block[:gi])
        return local + (start + block * size).astype(np.int32)


def TileCoder1D(low, high, tiles_per_dim, n_tilings, table_size=None, max_dense=2**22):
    """One group of ``n_tilings`` 1-D tilings per state variable (García et al. §7.3)."""
    return TileCoder(low, high, tiles_per_dim, n_tilings, table_size, True, max_dense)


def _rotl(x, r):
    return (x << jnp.uint32(r)) | (x >> jnp.uint32(32 - r))


def murmur3_32(words, seed):
    """MurmurHash3_x86_32 of uint32 ``words`` [..., n] (little-endian 4-byte blocks).

    ``seed``: uint32 broadcastable to ``words.shape[:-1]``. Returns uint32[...].
    Matches the reference C implementation (smhasher) for inputs of n whole words.
    """
    return murmur3_32_words([words[..., j] for j in range(words.shape[-1])], seed)


def murmur3_32_words(words, seed):
    """``murmur3_32`` of a list of n uint32 arrays (the words, each of the same shape)."""
    c1, c2 = jnp.uint32(0xCC9E2D51), jnp.uint32(0x1B873593)
    h = jnp.broadcast_to(jnp.asarray(seed, jnp.uint32), jnp.shape(words[0]))
    for w in words:  # n is static and small: unrolled
        k = _rotl(jnp.asarray(w).astype(jnp.uint32) * c1, 15) * c2
        h = _rotl(h ^ k, 13) * jnp.uint32(5) + jnp.uint32(0xE6546B64)
    h = h ^ jnp.uint32(4 * len(words))
    h = (h ^ (h >> jnp.uint32(16))) * jnp.uint32(0x85EBCA6B)
    h = (h ^ (h >> jnp.uint32(13))) * jnp.uint32(0xC2B2AE35)
    return h ^ (h >> jnp.uint32(16))


def hash_collision_rate(coder: TileCoder, points) -> dict:
    """How often distinct tiles share a hashed slot, over the tiles ``points`` visit.

    ``points``: float[N, n_dims]. Per tiling block, counts the distinct coordinate
    tuples visited and those whose slot is shared with another distinct tuple. Returns
    ``{"collision_rate", "expected_uniform", "distinct_tiles", "slots"}``: the measured
    fraction of distinct tiles that collide, and what an ideal uniform hash would give
    (1 - (1 - 1/m)^(n - 1) per block, averaged over tiles). Host-side diagnostic.
    """

    points = jnp.asarray(points)
    coords = np.asarray(jax.vmap(coder.coordinates)(points))  # [N, T, d]
    tiles = np.asarray(jax.vmap(coder.active_tiles)(points))  # [N, n_active]
    T = coder.n_tilings
    n_tiles = n_coll = 0
    expected = 0.0
    for gi, (group, size) in enumerate(zip(coder.groups, coder.slots_per_block)):
        for t in range(T):
            keys = coords[:, t, list(group)]
            uniq, first = np.unique(keys, axis=0, return_index=True)
            slots = tiles[first, gi * T + t]
            _, inv, counts = np.unique(slots, return_inverse=True, return_counts=True)
            n = len(uniq)
            n_tiles += n
            n_coll += int(np.sum(counts[inv] > 1))
            expected += n * (1.0 - (1.0 - 1.0 / size) ** (n - 1))
    return {
        "collision_rate": n_coll / n_tiles,
        "expected_uniform": expected / n_tiles,
        "distinct_tiles": n_tiles,
        "slots": int(coder.slots_per_block[0]),
    }
