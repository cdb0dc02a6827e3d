"""An independent float64 re-statement of the first IDRRL stage of Curran et al.'s code on
Mountain Car 3D, to measure its transfer statistic outside this repository's JAX learners.

What it restates (GitHub curranw/Core at 5fbd292, read, not translated): the MC3D domain
(``MountainCar3D.cpp``: uniform start over the box, v += 0.001·a − 0.0025·cos 3x clipped to
±0.07, x clipped to [−1.2, 0.6] keeping v, goal when both x ≥ 0.5, reward −1 and 0 at the
goal), the d = 1 stage of ``QTilesReuse`` (unscaled PCA of the demonstrations; the first
component's range over the 16 corners of the state box; 10 tiles of it; 10 tilings placed as
Sutton's ``tiles`` with one input; new tiles start at U[0, 0.01) per action), ``QTiles``'
ε = 0.1 choice with ties within 1e-6 broken at random, the update α/T·δ on each active tile
with δ = r + γ·max Q(s′) − Q(s, a) (the goal bootstraps too), and the statistic of
``QTilesReuse::update`` / ``is_converged``: per episode, the share of updates after which the
first-index argmax of Q(s, ·) is the same as before.

    python -m jaxrl_hrc.studies.curran.authors_d1 DEMOS.npz --episodes 700 --seed 0
"""

from __future__ import annotations

import argparse
import json

import numpy as np

LOW = np.array([-1.2, -1.2, -0.07, -0.07])
HIGH = np.array([0.6, 0.6, 0.07, 0.07])
PUSH = ((0, 0), (1, 0), (-1, 0), (0, 1), (0, -1))  # coast, ±x, ±y (the order does not matter)


def first_component(states) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(mean, first principal axis, low, high) of the unscaled PCA of ``states`` [N, 4], with the
    range of the projected box corners."""
    mean = states.mean(0)
    w, v = np.linalg.eigh(np.cov((states - mean).T))
    axis = v[:, np.argmax(w)]
    corners = np.array([[HIGH[i] if (k >> i) & 1 else LOW[i] for i in range(4)] for k in range(16)])
    z = (corners - mean) @ axis
    return mean, axis, float(z.min()), float(z.max())


def tile_keys(u: float, n_tilings: int) -> list[tuple[int, int]]:
    """Sutton's ``tiles`` for one input ``u`` (in tile widths): tiling j's tile coordinate."""
    q = int(np.floor(u * n_tilings))
    keys = []
    for j in range(n_tilings):  # one input: the tiling offset grows by 1 per tiling
        coord = q - ((q - j) % n_tilings) if q >= j else q + 1 + ((j - q - 1) % n_tilings) - n_tilings
        keys.append((j, coord))
    return keys


def mc3d_step(s: np.ndarray, a: int) -> tuple[np.ndarray, float, bool]:
    ax, ay = PUSH[a]
    s = s.copy()
    s[2] = np.clip(s[2] + ax * 0.001 - 0.0025 * np.cos(3 * s[0]), LOW[2], HIGH[2])
    s[3] = np.clip(s[3] + ay * 0.001 - 0.0025 * np.cos(3 * s[1]), LOW[3], HIGH[3])
    s[0] = np.clip(s[0] + s[2], LOW[0], HIGH[0])
    s[1] = np.clip(s[1] + s[3], LOW[1], HIGH[1])
    goal = bool(s[0] >= 0.5 and s[1] >= 0.5)
    return s, 0.0 if goal else -1.0, goal


class StageOne:
    """The d = 1 stage: a dict of tiles -> 5 action weights, created at U[0, 0.01) on first use."""

    def __init__(self, states, rng, n_tilings=10, n_tiles=10, alpha=0.1, gamma=0.99, epsilon=0.1):
        self.mean, self.axis, self.lo, self.hi = first_component(states)
        self.rng, self.T, self.n_tiles = rng, n_tilings, n_tiles
        self.alpha, self.gamma, self.epsilon = alpha, gamma, epsilon
        self.table: dict = {}

    def keys(self, s):
        u = ((s - self.mean) @ self.axis - self.lo) / (self.hi - self.lo) * self.n_tiles
        for k in (found := tile_keys(u, self.T)):
            if k not in self.table:
                self.table[k] = self.rng.random(len(PUSH)) / 100.0
        return found

    def q(self, keys):
        return sum(self.table[k] for k in keys)

    def act(self, q) -> int:
        if self.rng.random() < self.epsilon:
            return int(self.rng.integers(len(PUSH)))
        return int(self.rng.choice(np.flatnonzero(np.abs(q - q.max()) < 1e-6)))


def episode(stage: StageOne, max_steps: int = 2000) -> tuple[float, int, float]:
    """One training episode: (unchanged share of its updates, length, return)."""
    s = LOW + stage.rng.random(4) * (HIGH - LOW)
    same, ret, t = 0, 0.0, 0
    for t in range(1, max_steps + 1):
        keys = stage.keys(s)
        q = stage.q(keys)
        a = stage.act(q)
        s_next, r, goal = mc3d_step(s, a)
        delta = r + stage.gamma * stage.q(stage.keys(s_next)).max() - q[a]
        for k in keys:
            stage.table[k][a] += stage.alpha / stage.T * delta
        same += int(np.argmax(q)) == int(np.argmax(stage.q(keys)))
        ret += r
        s = s_next
        if goal:
            break
    return same / t, t, ret


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m jaxrl_hrc.studies.curran.authors_d1", description=__doc__.split("\n\n")[0]
    )
    ap.add_argument("demos", help="a demonstrations .npz (its 'states' [N, 4]: the PCA's data)")
    ap.add_argument("--episodes", type=int, default=700)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    stage = StageOne(np.load(args.demos)["states"].astype(np.float64), np.random.default_rng(args.seed))
    share, length, ret = np.array([episode(stage) for _ in range(args.episodes)]).T
    conv = "".join("1" if x > 0.95 else "0" for x in share)
    out = {
        "episodes": args.episodes,
        "seed": args.seed,
        "unchanged_quantiles_10_50_90": np.quantile(share, [0.1, 0.5, 0.9]).round(4).tolist(),
        "unchanged_median_last100": float(np.median(share[-100:])),
        "converged_share": float((share > 0.95).mean()),
        "longest_streak": max(len(r) for r in conv.split("0")),
        "return_first100": float(ret[:100].mean()),
        "return_last100": float(ret[-100:].mean()),
        "steps": int(length.sum()),
    }
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
