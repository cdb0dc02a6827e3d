"""PD-alone baseline on the ball table (Haslum 2019, §4.3).

The PD human balances alone while the robot holds still (zero actions), over a P × D grid
(P ∈ linspace(0.1, 1.25), D ∈ linspace(0.1, 1.1), v = 1.0 rad/s), ``--trials`` episodes
per cell from the same start positions in every cell. All cells × trials run as one
vmapped, jitted ``lax.scan``. Writes a summary JSON in the docs/guide/results.md format (``runs[0].extra`` holds
``P``, ``D`` and ``grid_return_mean`` indexed [P][D]) and a heatmap PNG next to it.

    PYTHONPATH=. python3 scripts/ball_table_pd_baseline.py --out docs/results/ball_table_pd_baseline.json
    PYTHONPATH=. python3 scripts/ball_table_pd_baseline.py --small --out /tmp/pd.json   # CPU, ~1 min
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from envs_mjx.ball_table import BallTable
from jaxrl_hrc.engine.store.atomic import atomic_write_json


def episode_returns(env, params, keys, P, D, v, n_steps=None):
    """Return [n] and episode length [n] of the PD human alone, one episode per (key, P, D, v).

    Rewards stop counting at the first ``terminated`` (ball on the railing); the episode is
    ``n_steps`` (default ``params.max_steps``, a Python int) long otherwise (the time limit).
    ``params`` may be traced (a jit argument) when ``n_steps`` is given.
    """
    zero = jnp.zeros(env.action_space(params).shape)
    n_steps = int(params.max_steps) if n_steps is None else int(n_steps)

    def one(key, p, d, speed):
        prm = params.replace(P_lo=p, P_hi=p, D_lo=d, D_hi=d, v_lo=speed, v_hi=speed)
        _, state = env.reset(key, prm)

        def body(carry, k):
            state, ret, alive, length = carry
            _, state, r, term, _, _ = env.step(k, state, zero, prm)
            ret = ret + jnp.where(alive, r, 0.0)
            length = length + alive.astype(jnp.int32)
            return (state, ret, alive & ~term, length), None

        init = (state, jnp.zeros(()), jnp.ones((), bool), jnp.zeros((), jnp.int32))
        (_, ret, _, length), _ = jax.lax.scan(body, init, jax.random.split(key, n_steps))
        return ret, length

    return jax.vmap(one)(keys, P, D, v)


def run_grid(p_values, d_values, trials, v=1.0, seed=0, robot=None, env=None, fn=None, **param_overrides):
    """Returns [nP, nD, trials], episode lengths [nP, nD, trials], wall seconds (with compile), params.

    ``robot`` None is BallTable's default model (fetch). ``env``/``fn`` (from an earlier call's
    ``grid_fn``) reuse one compiled program across param overrides: the params are an argument
    of the jitted function.
    """
    env = env or BallTable(dof=2, collaborator="pd", **({} if robot is None else {"robot": robot}))
    params = env.default_params().replace(**param_overrides)
    n_p, n_d = len(p_values), len(d_values)
    start_keys = jax.random.split(jax.random.PRNGKey(seed), trials)  # same starts in every cell
    P = jnp.repeat(jnp.asarray(p_values, jnp.float32), n_d * trials)
    D = jnp.tile(jnp.repeat(jnp.asarray(d_values, jnp.float32), trials), n_p)
    keys = jnp.tile(start_keys, (n_p * n_d, 1))
    V = jnp.full(P.shape, v, jnp.float32)
    fn = fn or grid_fn(env)
    t0 = time.time()
    ret, length = jax.block_until_ready(fn(params, keys, P, D, V))
    wall = time.time() - t0
    shape = (n_p, n_d, trials)
    return np.asarray(ret).reshape(shape), np.asarray(length).reshape(shape), wall, params


def grid_fn(env):
    """jit((params, keys, P, D, v) -> (returns, lengths)) for ``env``, episodes of ``max_steps`` steps."""
    n_steps = int(env.default_params().max_steps)
    return jax.jit(lambda prm, k, p, d, s: episode_returns(env, prm, k, p, d, s, n_steps))


def heatmap(path, p_values, d_values, grid, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    im = ax.imshow(grid, origin="lower", cmap="viridis", vmin=0, vmax=400, aspect="auto")
    ax.set_xticks(range(len(d_values)), [f"{d:.2f}" for d in d_values], rotation=45)
    ax.set_yticks(range(len(p_values)), [f"{p:.2f}" for p in p_values])
    ax.set_xlabel("D")
    ax.set_ylabel("P")
    for i in range(grid.shape[0]):
        for j in range(grid.shape[1]):
            ax.text(j, i, f"{grid[i, j]:.0f}", ha="center", va="center", fontsize=7, color="w")
    fig.colorbar(im, ax=ax, label="return (max 400)")
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_json(path):
    """The heatmap PNG next to a summary JSON of ``main`` (skipped, with a note, without matplotlib)."""
    path = Path(path)
    data = json.loads(path.read_text())
    extra = data["runs"][0]["extra"]
    try:
        heatmap(
            path.with_suffix(".png"),
            extra["P"],
            extra["D"],
            np.asarray(extra["grid_return_mean"]),
            f"PD alone, v = {extra['v_rad_per_s']} rad/s, {extra['trials_per_cell']} trials/cell",
        )
    except ImportError:
        print(f"matplotlib is not installed: no PNG (draw it later with --plot {path})")


def _cpu_name():
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return f"{line.split(':', 1)[1].strip()} ({os.cpu_count()} cores)"
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _versions():
    from importlib import metadata

    out = {}
    for name in ("jax", "mujoco", "mujoco-mjx", "gymnasium-robotics"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def _command(argv):
    """The command line that gives these numbers: argv without ``--out`` (where they go changes nothing)."""
    args, skip = [], False
    for a in argv:
        if skip or a == "--out" or a.startswith("--out="):
            skip = a == "--out"
            continue
        args.append(a)
    return " ".join(["python -m scripts.ball_table_pd_baseline", *args])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="summary JSON path (required unless --plot); the heatmap PNG goes next to it")
    ap.add_argument("--small", action="store_true", help="4 × 4 grid, 4 trials: a quick CPU run")
    ap.add_argument("--n-p", type=int, default=10)
    ap.add_argument("--n-d", type=int, default=10)
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--v", type=float, default=1.0, help="goal angular speed, rad/s")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--height-gain", type=float, default=None, help="override BallTableParams.height_gain")
    ap.add_argument("--roll-gain", type=float, default=None, help="override BallTableParams.roll_gain")
    ap.add_argument("--pd-delay", type=int, default=None, help="override BallTableParams.pd_delay (env steps)")
    ap.add_argument("--pos-rate", type=float, default=None, help="override BallTableParams.pos_rate (m per step)")
    ap.add_argument("--pd-noise", type=float, default=None, help="override BallTableParams.pd_noise (m)")
    ap.add_argument("--rot-rate", type=float, default=None, help="override BallTableParams.rot_rate (rad per step)")
    ap.add_argument("--robot", default="fetch", choices=("fetch", "mocap"), help="BallTable's robot option")
    ap.add_argument("--plot", metavar="JSON", help="only draw the heatmap PNG of a summary JSON written before")
    args = ap.parse_args(argv)
    if args.plot:
        return plot_json(args.plot)
    if not args.out:
        ap.error("--out is required (or --plot JSON)")
    n_p, n_d, trials = (4, 4, 4) if args.small else (args.n_p, args.n_d, args.trials)
    p_values = np.linspace(0.1, 1.25, n_p)
    d_values = np.linspace(0.1, 1.1, n_d)
    overrides = {
        k: v
        for k, v in (
            ("height_gain", args.height_gain),
            ("roll_gain", args.roll_gain),
            ("pd_delay", args.pd_delay),
            ("pos_rate", args.pos_rate),
            ("pd_noise", args.pd_noise),
            ("rot_rate", args.rot_rate),
        )
        if v is not None
    }

    t0 = time.time()
    ret, length, run_s, params = run_grid(p_values, d_values, trials, args.v, args.seed, args.robot, **overrides)
    grid = ret.mean(-1)
    n = ret.size
    summary = {
        "experiment": "ball_table_pd_baseline" + ("" if args.robot == "fetch" else f"_{args.robot}"),
        "device": jax.devices()[0].device_kind,
        "host_cpu": _cpu_name(),
        "date": time.strftime("%Y-%m-%d", time.gmtime()),
        "command": _command(argv if argv is not None else sys.argv[1:]),
        "versions": _versions(),
        "wall_s": round(time.time() - t0, 2),
        "runs": [
            {
                "variant": "pd_alone",
                "env": "BallTable",
                "n_seeds": trials,
                # one episode per (cell, trial): final return and AUC are both the mean return
                "final_return_mean": float(ret.mean()),
                "final_return_sem": float(ret.std(ddof=1) / np.sqrt(n)),
                "auc_mean": float(ret.mean()),
                "auc_sem": float(ret.std(ddof=1) / np.sqrt(n)),
                "extra": {
                    "P": [float(x) for x in p_values],
                    "D": [float(x) for x in d_values],
                    "grid_return_mean": grid.round(3).tolist(),
                    "grid_return_sem": (ret.std(-1, ddof=1) / np.sqrt(trials)).round(3).tolist(),
                    "grid_length_mean": length.mean(-1).round(2).tolist(),
                    "v_rad_per_s": args.v,
                    "trials_per_cell": trials,
                    "height_gain": float(params.height_gain),
                    "roll_gain": float(params.roll_gain),
                    "pd_delay": int(params.pd_delay),
                    "pos_rate": float(params.pos_rate),
                    "pd_noise": float(params.pd_noise),
                    "rot_rate": float(params.rot_rate),
                    "robot": args.robot,
                    "run_s_including_compile": round(run_s, 2),
                },
            }
        ],
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out, summary)
    plot_json(out)
    print(
        f"returns {grid.min():.1f} .. {grid.max():.1f}; P=1.0,D=0.2-ish cell: "
        f"{grid[np.abs(p_values - 1.0).argmin(), np.abs(d_values - 0.2).argmin()]:.1f}; wrote {out}"
    )
    return summary


if __name__ == "__main__":
    main()
