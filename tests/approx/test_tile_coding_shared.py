"""Tile coder options used for Curran et al.'s code: one shared hashed table, per-variable tiles."""

import jax
import numpy as np
import pytest

from jaxrl_hrc.approx.tile_coding import TileCoder, murmur3_32


def test_shared_table_indices_are_the_hash_alone():
    coder = TileCoder([0.0, 0.0], [1.0, 1.0], 10, 8, table_size=1000, shared=True)
    assert coder.n_features == 1000 and coder.hashed
    pts = np.random.default_rng(0).uniform(0, 1, (200, 2))
    tiles = np.asarray(jax.vmap(coder.active_tiles)(pts))
    coords = np.asarray(jax.vmap(coder.coordinates)(pts)).astype(np.uint32)  # [N, T, 2]
    want = np.asarray(murmur3_32(coords, np.arange(8, dtype=np.uint32)[None, :])) % 1000
    np.testing.assert_array_equal(tiles, want)
    assert tiles.min() >= 0 and tiles.max() < 1000
    # per tiling blocks (the default) offset each tiling by its block; shared does not
    per = TileCoder([0.0, 0.0], [1.0, 1.0], 10, 8, table_size=1000)
    np.testing.assert_array_equal(np.asarray(jax.vmap(per.active_tiles)(pts)), want + 1000 * np.arange(8))


def test_shared_needs_a_size():
    with pytest.raises(ValueError, match="needs table_size"):
        TileCoder([0.0], [1.0], 10, 4, shared=True)


def test_per_variable_tiles_and_dense_limit():
    # swimmer-like: 10 tiles on the angle, 1 on the velocity (Curran et al.'s resolution 0.1 / 1)
    coder = TileCoder([-3.2, -8.0], [3.2, 8.0], (10, 1), 4)
    assert coder.tiles_per_dim == (10, 1) and not coder.hashed and coder.n_features == 4 * 11 * 2
    vs = np.linspace(-8.0, 8.0, 33)
    c = np.asarray(jax.vmap(coder.coordinates)(np.stack([np.zeros_like(vs), vs], 1)))  # [33, T, 2]
    local = c[..., 1] - (np.arange(4) * 3) // 4  # minus the tiling's whole-tile displacement
    assert set(np.unique(local)) == {0, 1}  # one tile across the velocity range (+ the offset one)
    small = TileCoder([0.0, 0.0], [1.0, 1.0], 10, 4, max_dense=100)
    assert small.hashed  # 4 * 121 > 100 features: hashed
