#!/usr/bin/env bash
# Env steps per second of BallTable(robot="fetch") and BallTable(robot="mocap") on one GPU, and
# what bounds the Fetch model: the same rollout with the arms' joint limits off, with one solver
# iteration, and bare MJX physics steps of each scene (no env logic).
#
# Each row: BATCH envs, 6 DOF, uniform random actions, auto-reset, STEPS env steps in one jitted
# lax.scan (scripts/bench/ball_table.py's make_rollout); compile excluded, best of REPEATS.
#
#   OUT=runs/gpu/ball_table_speed bash scripts/gpu/ball_table_speed.sh                 # one H100
#   GPU=cpu BATCH=8 STEPS=5 REPEATS=1 OUT=/tmp/bts bash scripts/gpu/ball_table_speed.sh  # CPU dry run
#
# OUT, LIMIT, BUNDLE, GPU: see scripts/gpu/common.sh. BATCH (default 8192), STEPS (default 200),
# REPEATS (default 2), VARIANTS (default "fetch mocap fetch_iterations_1 fetch_no_joint_limits
# physics_fetch"; physics_mocap is the sixth). Needs mujoco, mujoco-mjx and gymnasium-robotics (the Fetch assets).
# PD_GRIDS (default 1): then the §5.1 PD-alone grid of each model (scripts/ball_table_pd_baseline.py;
# PD_SMALL=1 makes them 4 x 4 x 4 for a dry run).
# Writes $OUT/ball_table_speed.json (one row per variant), $OUT/ball_table_pd_baseline.json and
# $OUT/ball_table_pd_baseline_mocap.json (with their PNGs), and $OUT/logs/.
set -u
source scripts/gpu/common.sh
export BATCH=${BATCH:-8192} STEPS=${STEPS:-200} REPEATS=${REPEATS:-2}
export VARIANTS=${VARIANTS:-fetch mocap fetch_iterations_1 fetch_no_joint_limits physics_fetch}
# the program goes to a file first: a background job's stdin is /dev/null, not a here-document
cat > "$OUT/ball_table_speed.py" <<'EOF'
import copy, json, sys, time
from importlib import metadata
import os

import jax
import jax.numpy as jnp
from mujoco import mjx

from envs_mjx.ball_table import BallTable
from scripts.bench.ball_table import make_rollout

batch, steps, repeats = (int(os.environ[k]) for k in ("BATCH", "STEPS", "REPEATS"))


def timed(fn, make_args):
    t0 = time.perf_counter()
    jax.block_until_ready(fn(*make_args(0)))
    compile_s = time.perf_counter() - t0
    best = float("inf")
    for r in range(repeats):
        args = make_args(r + 1)
        t0 = time.perf_counter()
        jax.block_until_ready(fn(*args))
        best = min(best, time.perf_counter() - t0)
    return best, compile_s


def env_row(name, env):
    params = env.default_params()
    fn = make_rollout(env, params, steps)
    best, compile_s = timed(fn, lambda r: (jax.random.split(jax.random.PRNGKey(r), batch),))
    m = env.mj_model
    return {"variant": name, "batch": batch, "steps": steps, "seconds": best, "compile_plus_first_s": compile_s,
            "env_steps_per_s": batch * steps / best, "nv": int(m.nv), "njnt_limited": int(m.jnt_limited.sum()),
            "iterations": int(m.opt.iterations), "ls_iterations": int(m.opt.ls_iterations)}


def physics_row(name, env):
    """Bare mjx.step of the scene (physics steps/s), batch copies of the rest state."""
    mx, d0 = env._mx, env._d0.replace(qpos=jnp.asarray(env._qpos0, jnp.float32))
    step = jax.jit(jax.vmap(lambda d: jax.lax.scan(lambda d, _: (mjx.step(mx, d), None), d, None, length=steps)[0]))
    ds = jax.tree_util.tree_map(lambda x: jnp.broadcast_to(x, (batch,) + x.shape), d0)
    best, compile_s = timed(step, lambda r: (ds,))
    return {"variant": name, "batch": batch, "physics_steps": steps, "seconds": best,
            "compile_plus_first_s": compile_s, "physics_steps_per_s": batch * steps / best}


def no_limits(env):
    """The env on a copy of its model with every joint limit off (the Fetch model is cached, shared)."""
    env.mj_model = copy.copy(env.mj_model)
    env.mj_model.jnt_limited[:] = 0
    env._mx = mjx.put_model(env.mj_model)
    env._d0 = mjx.make_data(env.mj_model)  # fewer constraint rows
    return env


VARIANTS = {
    "fetch": lambda: env_row("fetch", BallTable(dof=6, robot="fetch")),
    "mocap": lambda: env_row("mocap", BallTable(dof=6, robot="mocap")),
    "fetch_iterations_1": lambda: env_row(
        "fetch_iterations_1", BallTable(dof=6, robot="fetch", iterations=1, ls_iterations=4)
    ),
    "fetch_no_joint_limits": lambda: env_row("fetch_no_joint_limits", no_limits(BallTable(dof=6, robot="fetch"))),
    "physics_fetch": lambda: physics_row("physics_fetch", BallTable(dof=6, robot="fetch")),
    "physics_mocap": lambda: physics_row("physics_mocap", BallTable(dof=6, robot="mocap")),
}


def version(name):
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:  # e.g. files on PYTHONPATH without their metadata
        return None


rows = []
out = {"name": "ball_table_speed", "device": jax.devices()[0].device_kind, "backend": jax.default_backend(),
       "date": time.strftime("%Y-%m-%d", time.gmtime()),
       "versions": {p: version(p) for p in ("jax", "mujoco", "mujoco-mjx", "gymnasium-robotics")},
       "env": "BallTable(dof=6, collaborator='pd'), AutoReset, uniform random actions", "rows": rows}
for name in os.environ["VARIANTS"].split():
    rows.append(VARIANTS[name]())
    print(rows[-1], flush=True)
    json.dump(out, open(sys.argv[1], "w"), indent=1)  # after every row: a later failure keeps these
EOF
job speed 0-3 "$GPU" python3 "$OUT/ball_table_speed.py" "$OUT/ball_table_speed.json"
wait
# then the PD-alone grids of both models (the committed docs/results/ball_table_pd_baseline*.json)
if [ "${PD_GRIDS:-1}" = 1 ]; then
  job pd_grid_fetch 0-3 "$GPU" python3 -m scripts.ball_table_pd_baseline ${PD_SMALL:+--small} \
    --out "$OUT/ball_table_pd_baseline.json"
  wait
  job pd_grid_mocap 0-3 "$GPU" python3 -m scripts.ball_table_pd_baseline ${PD_SMALL:+--small} --robot mocap \
    --out "$OUT/ball_table_pd_baseline_mocap.json"
  wait
fi
cat "$OUT/logs/speed.log"
cat "$OUT/jobs.txt"
