"""Evaluating one trained group of the suite, in three stages saved one by one.

After a group's sweep (``OUT/train/<group>/``) its final policies are evaluated:

- ``curves`` (``<group>_curves.npz``, ``curves`` [B, K, starts], ``curve_steps`` [K]): every
  learner's policy snapshots with its training partner from standard starts (Figs. 5.2, 5.4);
- ``grid`` (``OUT/eval/<group>.npz``, ``returns`` [B, nP·nD + 1, T]): every learner with the
  PD collaborator over the §5.1 grid at ``eval.v`` plus the alone cell (P = D = 0);
- ``v_extra`` (``<group>_v_extra.npz``, ``v_extra`` [B', V, nP, nD, T']): the learners of
  the regimes trained over a v range on the grid at each ``eval.v_extra`` speed (§4.3.1).

Each stage is one batched program over all the group's learners, saved as soon as it ends, so a
run cut in the middle keeps the stages before (a rerun with the same folder does only the rest;
a file is reused when its fingerprint, the eval settings that stage depends on and the group's
training config, matches). ``Programs`` compiles the three programs in a background thread from
the shapes the group's carries will have, while the group trains: on a GPU each compile of the
Fetch model's episode scan costs tens of seconds that would otherwise come after training.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import threading
import time
from pathlib import Path

import jax
import numpy as np

from jaxrl_hrc.algos import ppo
from jaxrl_hrc.engine.store.atomic import atomic_write_bytes
from jaxrl_hrc.studies.hrc import curves as curve_eval
from jaxrl_hrc.studies.hrc import grid_eval
from jaxrl_hrc.studies.hrc.trained import abstract_carry, final_carries, make_env

# the order they run in: the curves are cheap (a tenth of the grid's episodes), then the grid
# (most of the thesis's numbers), then the speeds the thesis does not report on the grid
STAGES = ("curves", "grid", "v_extra")
# the eval keys each stage's numbers depend on (the PD-alone grid: grid and v_extra at once)
STAGE_KEYS = {
    "grid": ("n_p", "n_d", "trials", "v", "seed", "deterministic"),
    "curves": ("curve_starts", "curve_seed"),
    "v_extra": ("n_p", "n_d", "v_extra", "v_extra_trials", "trials", "seed", "deterministic"),
    "pd_alone": ("n_p", "n_d", "trials", "v", "seed", "v_extra", "v_extra_trials"),
}


def _say(msg: str) -> None:
    print(f"[hrc] {msg}", flush=True)


def stage_path(out: Path, group: str, stage: str) -> Path:
    """Where a group's stage is saved: ``eval/<group>.npz`` for the grid, else ``eval/<group>_<stage>.npz``."""
    return out / "eval" / (f"{group}.npz" if stage == "grid" else f"{group}_{stage}.npz")


def save_npz(path: Path, **arrays) -> None:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def eval_fingerprint(cfg, train_dir: Path | None = None, stage: str = "grid") -> str:
    """What a stage's file depends on: its ``eval`` keys (``STAGE_KEYS``), the robot model and, for a
    trained group, its training config (a group retrained differently is evaluated again).
    ``train_dir`` None: the PD-alone grid (no policy, so how policies act is not part of it)."""
    keys = STAGE_KEYS["pd_alone" if train_dir is None else stage]
    meta = {"stage": "pd_alone" if train_dir is None else stage, "eval": {k: cfg.eval[k] for k in keys}}
    meta["robot"] = cfg.env["robot"]
    if train_dir is not None:
        meta["train_config_sha256"] = hashlib.sha256((train_dir / "config.yaml").read_bytes()).hexdigest()
    return json.dumps(meta, sort_keys=True)


def load_current(path: Path, fingerprint: str):
    """The arrays of an evaluation file if it was made for ``fingerprint``, else None."""
    if not path.exists():
        return None
    with np.load(path) as z:
        if "fingerprint" in z and str(z["fingerprint"]) == fingerprint:
            return {k: z[k] for k in z.files if k not in ("fingerprint", "wall_s")}
    _say(f"{path.name}: made with other eval settings or another training run, not reused")
    return None


def grid_cells(cfg):
    """P values, D values and the cells [nP·nD + 1, 2] (the grid, then the alone cell)."""
    p_values, d_values = grid_eval.grid_values(cfg.eval["n_p"], cfg.eval["n_d"])
    return p_values, d_values, grid_eval.grid_cells(p_values, d_values, [grid_eval.ALONE])


def v_extra_cells(cfg):
    """The grid once per ``eval.v_extra`` speed: cells [V·nP·nD, 2], speeds [V·nP·nD], trials."""
    grid = grid_cells(cfg)[2][:-1]
    vs = list(cfg.eval["v_extra"])
    cells = np.concatenate([grid] * len(vs)) if vs else np.zeros((0, 2))
    speeds = np.repeat(np.asarray(vs, np.float64), len(grid))
    return cells, speeds, cfg.eval["v_extra_trials"] or cfg.eval["trials"]


def by_speed(cfg, returns):
    """[..., V·nP·nD, T] -> [..., V, nP, nD, T]."""
    r = np.asarray(returns)
    return r.reshape(r.shape[:-2] + (len(cfg.eval["v_extra"]), cfg.eval["n_p"], cfg.eval["n_d"], r.shape[-1]))


def v_extra_learners(regimes, seeds: int) -> np.ndarray:
    """Batch indices (regime-major, as in the sweep) of the regimes trained over a v range."""
    return np.asarray([i * seeds + s for i, r in enumerate(regimes) if r.trains_v_range for s in range(seeds)], int)


def _plain(tree):
    """ShapeDtypeStructs without weak types (the arrays read back from checkpoints have none)."""
    return jax.tree_util.tree_map(lambda s: jax.ShapeDtypeStruct(np.shape(s), s.dtype), tree)


class Programs:
    """The evaluation programs of one group and their arguments other than the policies.

    ``start()`` compiles them in a background thread from the carries' shapes
    (``trained.abstract_carry``); ``run(stage, policies)`` uses the compiled program when it is
    ready and matches, else jits as usual (same numbers either way: the same function).
    """

    def __init__(self, cfg, exp, regimes):
        env, params, v = make_env(exp)
        self.cfg, self.regimes, e = cfg, regimes, cfg.eval
        self.config = ppo.net_config(v.static, env)
        self.carry_shape, batch = abstract_carry(exp)
        self.env_params = batch.env_params
        act = grid_eval.policy_act if e["deterministic"] else grid_eval.sampled_act
        cells = grid_cells(cfg)[2]
        self.fns, self.args = {}, {}
        self.fns["grid"] = grid_eval.make_cell_returns(env, params, act)
        self.args["grid"] = (
            cells,
            np.full(len(cells), e["v"], np.float32),
            grid_eval.start_keys(e["trials"], e["seed"]),
        )
        self.v_idx = v_extra_learners(regimes, cfg.seeds)
        vx_cells, vx_speeds, vx_trials = v_extra_cells(cfg)
        if len(self.v_idx) and len(vx_cells):
            self.fns["v_extra"] = self.fns["grid"]
            self.args["v_extra"] = (vx_cells, vx_speeds.astype(np.float32), grid_eval.start_keys(vx_trials, e["seed"]))
        self.snapshot_every = v.static["snapshot_every"]
        if self.snapshot_every > 0:
            max_steps = int(params.max_steps)
            self.fns["curves"] = curve_eval.make_curve_returns(env, max_steps, act)
            self.args["curves"] = (self.env_params, grid_eval.start_keys(e["curve_starts"], e["curve_seed"]))
            self.curve_steps = np.asarray(
                ppo.snapshot_steps(
                    self.snapshot_every,
                    ppo.make_trainer(v.static, env).n_updates,
                    v.static["num_envs"] * v.static["num_steps"],
                )
            )
        self._compiled, self._ready, self._thread = {}, {}, None

    @property
    def stages(self) -> tuple:
        return tuple(s for s in STAGES if s in self.fns)

    def policies(self, carry, stage: str):
        """The policies a stage evaluates, from a (concrete or abstract) batch of carries."""
        if stage == "curves":
            return ppo.snapshot_policies(carry, self.config)
        pol = ppo.policy_from_carry(carry, self.config)
        return jax.tree_util.tree_map(self._v_rows, pol) if stage == "v_extra" else pol

    def _v_rows(self, x):
        """Rows ``v_idx`` of a batched leaf (concrete) or of its shape (abstract)."""
        if isinstance(x, jax.ShapeDtypeStruct):
            return jax.ShapeDtypeStruct((len(self.v_idx),) + tuple(x.shape[1:]), x.dtype)
        return x[self.v_idx]

    def _compile_all(self, stages, wait_for, timeout):
        if jax.default_backend() != "cpu":  # below the host thread that drives the card's while loops
            try:  # (Linux: per thread); on a CPU backend training and compiles share the cores as equals
                os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), 10)
            except (AttributeError, OSError):
                pass
        t0 = time.monotonic()
        while wait_for is not None and not (wait_for.is_dir() and any(wait_for.iterdir())):
            if time.monotonic() - t0 > timeout:
                break
            time.sleep(2.0)
        for s in stages:
            try:
                pol = _plain(self.policies(self.carry_shape, s))
                self._compiled[s] = jax.jit(self.fns[s]).lower(pol, *self.args[s]).compile()
            except Exception as err:  # noqa: BLE001 - the stage then compiles when it runs
                _say(f"precompile {s}: {type(err).__name__}: {err}; compiling when it runs")
            finally:
                self._ready[s].set()

    def start(self, stages=None, wait_for: Path | None = None, timeout: float = 600.0) -> None:
        """Compile ``stages`` (default all) in a background thread, once the folder ``wait_for``
        holds a file (say, training's first checkpoint: its own compile is done) or after
        ``timeout`` s, so the compiles do not compete with the training program's."""
        stages = self.stages if stages is None else stages
        self._ready = {s: threading.Event() for s in stages}
        self._thread = threading.Thread(target=self._compile_all, args=(stages, wait_for, timeout), daemon=True)
        self._thread.start()

    def run(self, stage: str, carry):
        """The stage's raw output (numpy) for the group's concrete carries."""
        if stage in self._ready:  # compiling in the background: wait for this stage's program only
            self._ready[stage].wait()
        pol = self.policies(carry, stage)
        prog = self._compiled.get(stage)
        if prog is not None:
            try:
                return np.asarray(prog(pol, *self.args[stage]))
            except Exception as err:  # noqa: BLE001 - a shape or dtype the shapes did not foresee, say
                _say(f"precompiled {stage} did not fit ({err}); compiling it now")
        return np.asarray(jax.jit(self.fns[stage])(pol, *self.args[stage]))


def _stage_arrays(programs: Programs, stage: str, carry) -> dict:
    out = programs.run(stage, carry)
    if stage == "grid":
        return {"returns": out}
    if stage == "curves":
        return {"curves": out, "curve_steps": programs.curve_steps}
    return {"v_extra": by_speed(programs.cfg, out)}


def evaluate_group(cfg, exp, regimes, train_dir: Path, out: Path, programs=None, assemble_only=False):
    """The group's stages (reused when current; else run and saved one by one, unless
    ``assemble_only``): a dict with ``returns``, ``curves``/``curve_steps``, ``v_extra`` as
    made, or None when the grid stage is missing. ``programs``: this group's ``Programs``
    (maybe compiling already); None builds them when a stage has to run."""
    found, carry, group = {}, None, regimes[0].group
    if programs is None and not assemble_only:
        programs = Programs(cfg, exp, regimes)
    for stage in programs.stages if programs is not None else STAGES:
        path, fp = stage_path(out, group, stage), eval_fingerprint(cfg, train_dir, stage)
        got = load_current(path, fp)
        if got is None and not assemble_only:
            t0 = time.perf_counter()
            if carry is None:
                carry = final_carries(exp, train_dir)[0]
            got = _stage_arrays(programs, stage, carry)
            save_npz(path, **got, wall_s=time.perf_counter() - t0, fingerprint=fp)
            _say(f"eval_{group} {stage}: {time.perf_counter() - t0:.1f} s")
        found.update(got or {})
    return found if "returns" in found else None
