"""Haslum 2019's suite: train every regime × DOF with PPO, evaluate on the P × D grid.

Stages, each timed and printed:
1. PD alone over the grid (§5.1 baseline), robot still.
2. Per static group (one DOF/obs/mode; ``regimes.by_group``): one ``run_experiment``
   sweep training all its regimes × seeds in one jit per chunk (regimes are zipped grid
   points of the traced P/D/v ranges), into ``OUT/train/<group>/``.
3. Per group: the final PPO carries (the sweep's last checkpoints) -> policies, all
   evaluated in one jit at the grid cells plus the alone cell (P = D = 0); the regimes
   trained over a v range also on the grid at each ``eval.v_extra`` speed (§4.3.1); and
   every learner's policy snapshots with its training partner from standard starts
   (``curves``, Figs. 5.2/5.4), when ``ppo.static.snapshot_every`` keeps them.
4. ``OUT/hrc.json`` (one run per regime × DOF, ``summary.regime_run``) and the figures
   in ``OUT/plots/``.

Resumable: a group whose training finished (``summary.json`` of the same config) is not
trained again, a killed one continues from its last checkpoint chunk
(``run_experiment(resume=True)``), and finished evaluations (``OUT/eval/*.npz``) are
reused when they were made with the same ``eval`` settings and, for a group, from the
same training config (a fingerprint stored in each file); otherwise they are redone.
"""

from __future__ import annotations

import hashlib
import io
import json
import time
from pathlib import Path

import jax
import numpy as np
import yaml

import envs_mjx
from jaxrl_hrc.algos import ppo
from jaxrl_hrc.engine.grid import build_batch, grid_points, take
from jaxrl_hrc.engine.store.atomic import atomic_write_bytes, atomic_write_json, atomic_write_text
from jaxrl_hrc.engine.store.checkpoint import load_checkpoint
from jaxrl_hrc.engine.store.run_info import device_name, run_info
from jaxrl_hrc.engine.sweep import resolved_config, run_experiment
from jaxrl_hrc.studies.hrc import curves as curve_eval
from jaxrl_hrc.studies.hrc import grid_eval
from jaxrl_hrc.studies.hrc.regimes import by_group, suite_regimes
from jaxrl_hrc.studies.hrc.suite_config import SuiteConfig, group_experiment
from jaxrl_hrc.studies.hrc.summary import regime_run, split_returns


def _say(msg: str) -> None:
    print(f"[hrc] {msg}", flush=True)


def _make_env(exp):
    v = exp.variants[0]
    env, params = envs_mjx.make(v.env_name, **v.env_static)
    return env, params.replace(**v.env_params), v


def training_finished(exp, train_dir: Path) -> bool:
    """True when ``train_dir`` holds the finished sweep of exactly ``exp``."""
    cfg_path, summary = train_dir / "config.yaml", train_dir / "summary.json"
    if not (cfg_path.exists() and summary.exists()):
        return False
    # compare through a YAML round trip, the way run_experiment wrote it
    want = yaml.safe_load(yaml.safe_dump(resolved_config(exp), sort_keys=False))
    return yaml.safe_load(cfg_path.read_text()) == want


def final_carries(exp, train_dir: Path):
    """The final PPO carries of a finished sweep, batched [B] in batch order, with the env,
    its default params and the sweep's batch (``batch.env_params``: each learner's).

    Read from the sweep's checkpoints (each memory group's whole carry after its last
    chunk); a group's file may be padded to the device count, so its size is read from
    the file and the padding dropped.
    """
    env, params, v = _make_env(exp)
    trainer = ppo.make_trainer(v.static, env)
    batch = build_batch(
        grid_points(exp.axes, exp.mode), np.arange(exp.seed_offset, exp.seed_offset + exp.seeds), v.hparams, params
    )
    one = jax.eval_shape(trainer.init, batch.keys[0], take(batch.hparams, 0), take(batch.env_params, 0))
    parts = []
    for path in (train_dir / "checkpoints").glob(f"{v.name}__g*.npz"):
        with np.load(path) as z:  # leaf_0's leading axis is the (padded) group size
            n = int(z["leaf_0"].shape[0])
        like = jax.tree_util.tree_map(lambda s: jax.ShapeDtypeStruct((n,) + s.shape, s.dtype), one)
        carry, meta = load_checkpoint(path, like)
        if int(meta["updates_done"]) != trainer.n_updates:
            raise RuntimeError(f"{path}: training unfinished ({meta['updates_done']}/{trainer.n_updates} updates)")
        start, stop = meta["group"]
        parts.append((start, jax.tree_util.tree_map(lambda x: x[: stop - start], carry)))
    parts.sort(key=lambda p: p[0])
    if sum(jax.tree_util.tree_leaves(p[1])[0].shape[0] for p in parts) != batch.size:
        raise RuntimeError(f"{train_dir}: checkpoints do not cover the batch of {batch.size}")
    carry = jax.tree_util.tree_map(lambda *xs: np.concatenate(xs), *[p[1] for p in parts])
    return carry, env, params, batch, v.static


def final_policies(exp, train_dir: Path):
    """The trained ``PolicyParams`` of a finished sweep, batched [B] in batch order."""
    carry, env, params, _, static = final_carries(exp, train_dir)
    return ppo.policy_from_carry(carry, ppo.net_config(static, env)), env, params


def _save_npz(path: Path, **arrays) -> None:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def _cells(cfg: SuiteConfig):
    p_values, d_values = grid_eval.grid_values(cfg.eval["n_p"], cfg.eval["n_d"])
    return p_values, d_values, grid_eval.grid_cells(p_values, d_values, [grid_eval.ALONE])


def _v_extra_cells(cfg: SuiteConfig):
    """The grid once per ``eval.v_extra`` speed: cells [V·nP·nD, 2], speeds [V·nP·nD], trials."""
    grid = _cells(cfg)[2][:-1]
    vs = list(cfg.eval["v_extra"])
    cells = np.concatenate([grid] * len(vs)) if vs else np.zeros((0, 2))
    speeds = np.repeat(np.asarray(vs, np.float64), len(grid))
    return cells, speeds, cfg.eval["v_extra_trials"] or cfg.eval["trials"]


def _by_speed(cfg: SuiteConfig, returns):
    """[..., V·nP·nD, T] -> [..., V, nP, nD, T]."""
    r = np.asarray(returns)
    return r.reshape(r.shape[:-2] + (len(cfg.eval["v_extra"]), cfg.eval["n_p"], cfg.eval["n_d"], r.shape[-1]))


def v_extra_learners(regimes, seeds: int) -> np.ndarray:
    """Batch indices (regime-major, as in the sweep) of the regimes trained over a v range."""
    return np.asarray([i * seeds + s for i, r in enumerate(regimes) if r.trains_v_range for s in range(seeds)], int)


def eval_fingerprint(cfg: SuiteConfig, train_dir: Path | None = None) -> str:
    """What an evaluation file depends on: the ``eval`` settings and, for a trained group,
    its training config (so a group retrained differently in the same folder is evaluated
    again instead of reporting the old policies' grid)."""
    # (PD alone has no policy, so how policies act is not part of its fingerprint)
    meta = {"eval": cfg.eval if train_dir is not None else {k: v for k, v in cfg.eval.items() if k != "deterministic"}}
    meta["robot"] = cfg.env["robot"]
    if train_dir is not None:
        meta["train_config_sha256"] = hashlib.sha256((train_dir / "config.yaml").read_bytes()).hexdigest()
    return json.dumps(meta, sort_keys=True)


def load_current(path: Path, fingerprint: str):
    """The arrays of an evaluation file (``returns`` and, for groups, ``v_extra``, ``curves``,
    ``curve_steps`` when made) if it was made for ``fingerprint``, else None."""
    if not path.exists():
        return None
    with np.load(path) as z:
        if "fingerprint" in z and str(z["fingerprint"]) == fingerprint:
            return {k: z[k] for k in z.files if k not in ("fingerprint", "wall_s")}
    _say(f"{path.name}: made with other eval settings or another training run, not reused")
    return None


def _pd_alone(cfg: SuiteConfig, out: Path, assemble_only: bool = False):
    """PD alone over the grid: ``returns`` [nP, nD, T] at ``eval.v``, ``v_extra`` [V, nP, nD, T']."""
    path = out / "eval" / "pd_alone.npz"
    fingerprint = eval_fingerprint(cfg)
    found = load_current(path, fingerprint)
    if found is None and assemble_only:
        raise FileNotFoundError(f"{path}: no PD-alone grid for these eval settings (assemble only)")
    if found is None:
        t0 = time.perf_counter()
        p_values, d_values, cells = _cells(cfg)
        env, params = envs_mjx.make("BallTable", dof=2, collaborator="pd", robot=cfg.env["robot"])
        e, (n_p, n_d) = cfg.eval, (cfg.eval["n_p"], cfg.eval["n_d"])
        grid = cells[:-1]
        vx_cells, vx_speeds, vx_trials = _v_extra_cells(cfg)
        if vx_trials == e["trials"]:  # one program for both
            both = np.concatenate([grid, vx_cells])
            speeds = np.concatenate([np.full(len(grid), e["v"]), vx_speeds])
            r = grid_eval.pd_alone(env, params, both, speeds, e["trials"], e["seed"])
            main, vx = r[: len(grid)], r[len(grid) :]
        else:
            main = grid_eval.pd_alone(env, params, grid, e["v"], e["trials"], e["seed"])
            vx = grid_eval.pd_alone(env, params, vx_cells, vx_speeds, vx_trials, e["seed"])
        found = {"returns": main.reshape(n_p, n_d, e["trials"]), "v_extra": _by_speed(cfg, vx)}
        _save_npz(path, **found, P=p_values, D=d_values, wall_s=time.perf_counter() - t0, fingerprint=fingerprint)
    return found


def _work_times(out: Path, groups) -> dict:
    """Seconds each finished stage took when it ran (in whichever process or call ran it), read
    from its results: training from the sweep's summary.json, evaluations from their .npz."""
    times = {}
    for name, path in [("pd_alone", out / "eval" / "pd_alone.npz")] + [
        (f"eval_{g}", out / "eval" / f"{g}.npz") for g in groups
    ]:
        if path.exists():
            with np.load(path) as z:
                if "wall_s" in z:
                    times[name] = round(float(z["wall_s"]), 2)
    for g in groups:
        summary = out / "train" / g / "summary.json"
        if summary.exists():
            times[f"train_{g}"] = json.loads(summary.read_text()).get("wall_s")
    return times


def _evaluate_group(cfg: SuiteConfig, exp, regimes, train_dir: Path, path: Path, assemble_only: bool = False):
    """The group's evaluations (see ``load_current``): reused if current, else evaluated
    (None when ``assemble_only``). ``returns`` [B, nP·nD + 1, T]; ``v_extra`` [B', V, nP, nD, T']
    for the learners of the regimes trained over a v range (``v_extra_learners``);
    ``curves`` [B, K, curve_starts]."""
    fingerprint = eval_fingerprint(cfg, train_dir)
    found = load_current(path, fingerprint)
    if found is not None or assemble_only:
        return found
    t0 = time.perf_counter()
    carry, env, params, batch, static = final_carries(exp, train_dir)
    config = ppo.net_config(static, env)
    policies = ppo.policy_from_carry(carry, config)
    e = cfg.eval
    cells, det = _cells(cfg)[2], e["deterministic"]
    idx = v_extra_learners(regimes, cfg.seeds)
    vx_cells, vx_speeds, vx_trials = _v_extra_cells(cfg)
    if not (len(idx) and len(vx_cells)):
        found = {
            "returns": grid_eval.evaluate_cells(
                env, params, policies, cells, e["v"], e["trials"], e["seed"], deterministic=det
            )
        }
    elif vx_trials == e["trials"]:  # one program: every policy at every speed (fewer compiles)
        both = np.concatenate([cells, vx_cells])
        speeds = np.concatenate([np.full(len(cells), e["v"]), vx_speeds])
        r = grid_eval.evaluate_cells(env, params, policies, both, speeds, e["trials"], e["seed"], deterministic=det)
        found = {"returns": r[:, : len(cells)], "v_extra": _by_speed(cfg, r[idx, len(cells) :])}
    else:  # a second program for the v-range learners alone, with their own trial count
        found = {
            "returns": grid_eval.evaluate_cells(
                env, params, policies, cells, e["v"], e["trials"], e["seed"], deterministic=det
            )
        }
        sub = jax.tree_util.tree_map(lambda x: x[idx], policies)
        vx = grid_eval.evaluate_cells(env, params, sub, vx_cells, vx_speeds, vx_trials, e["seed"], deterministic=det)
        found["v_extra"] = _by_speed(cfg, vx)
    if carry.snapshots is not None:
        snaps = ppo.snapshot_policies(carry, config)
        found["curves"] = curve_eval.curve_returns(env, batch.env_params, snaps, e["curve_starts"], e["curve_seed"])
        n_updates = ppo.make_trainer(static, env).n_updates
        found["curve_steps"] = np.asarray(
            ppo.snapshot_steps(static["snapshot_every"], n_updates, static["num_envs"] * static["num_steps"])
        )
    _save_npz(path, **found, wall_s=time.perf_counter() - t0, fingerprint=fingerprint)
    return found


def group_extras(cfg: SuiteConfig, regimes, found: dict, pd: dict) -> list[dict]:
    """Per regime of a group, the ``regime_run`` keywords of its v_extra grids and curves."""
    s, out, j = cfg.seeds, [], 0
    for i, r in enumerate(regimes):
        kw = {}
        if r.trains_v_range and "v_extra" in found:
            kw["v_extra"] = (list(cfg.eval["v_extra"]), found["v_extra"][j * s : (j + 1) * s], pd["v_extra"].mean(-1))
            j += 1
        if "curves" in found:
            kw["curve"] = (found["curves"][i * s : (i + 1) * s], found["curve_steps"])
        out.append(kw)
    return out


class _StageTimer:
    """Runs named stages, printing and recording how long each took (``this_run_s``)."""

    def __init__(self):
        self.seconds = {}

    def __call__(self, name, fn):
        t0 = time.perf_counter()
        result = fn()
        self.seconds[name] = round(time.perf_counter() - t0, 2)
        _say(f"{name}: {self.seconds[name]:.1f} s")
        return result


def _group_results(cfg: SuiteConfig, out: Path, group: str, regimes, stage, show_progress, assemble_only):
    """Train (or resume, or skip) one static group and evaluate it on the grid.

    Returns ``(regimes, returns, train_dir)``, or None when ``assemble_only`` finds its
    training or evaluation unfinished."""
    exp = group_experiment(cfg, group, regimes)
    train_dir = out / "train" / group
    if training_finished(exp, train_dir):
        _say(f"train_{group}: finished earlier, skipped")
    elif assemble_only:
        _say(f"train_{group}: not finished, left out (assemble only)")
        return None
    else:
        stage(f"train_{group}", lambda: run_experiment(exp, train_dir, resume=True, show_progress=show_progress))
    returns = stage(
        f"eval_{group}",
        lambda: _evaluate_group(cfg, exp, regimes, train_dir, out / "eval" / f"{group}.npz", assemble_only),
    )
    if returns is None:
        _say(f"eval_{group}: not finished, left out (assemble only)")
        return None
    return regimes, returns, train_dir


def _summary(cfg: SuiteConfig, out: Path, groups, runs, devices, missing, pd, this_run_s) -> dict:
    """The hrc.json dict (``wall_s`` still None: set when the suite call ends)."""
    p_values, d_values, _ = _cells(cfg)
    pd_grid = pd["returns"].mean(-1)
    return {
        "experiment": cfg.experiment,
        # where the policies were trained (an assembly or resume elsewhere does not change it)
        "device": ", ".join(sorted({d for d in devices if d})) or device_name(),
        "wall_s": None,
        "runs": runs,
        "pd_alone": {
            "P": np.round(p_values, 4).tolist(),
            "D": np.round(d_values, 4).tolist(),
            "grid_return_mean": np.round(pd_grid, 3).tolist(),
            "trials_per_cell": cfg.eval["trials"],
            "v_rad_per_s": cfg.eval["v"],
            "v_extra": {
                "v": list(cfg.eval["v_extra"]),
                "grid_return_mean": np.round(pd["v_extra"].mean(-1), 3).tolist(),
                "trials_per_cell": int(pd["v_extra"].shape[-1]),
            },
        },
        "robot": cfg.env["robot"],
        # stages_s: what each stage took when it did its work; this_run_s: this call (0 = done before)
        "stages_s": _work_times(out, groups),
        "this_run_s": this_run_s,
        "config": cfg.resolved(),
        "missing_groups": missing,
    }


def run_suite(
    cfg: SuiteConfig, out_dir, show_progress: bool = True, assemble_only: bool = False, pd_alone_only: bool = False
) -> dict | None:
    """Run (or resume) the whole suite into ``out_dir``; return the hrc.json dict.

    ``assemble_only``: train and evaluate nothing; summarise and plot the groups whose
    training and evaluation already finished (say, on a GPU), listing the others.
    ``pd_alone_only``: compute (or reuse) the PD-alone baseline grid and stop, returning None;
    several processes that each run some groups into the same folder then share it.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "suite_config.yaml", yaml.safe_dump(cfg.resolved(), sort_keys=False))
    if not (out / "run_info.json").exists():  # a resume elsewhere (say, plotting on a CPU) keeps the first
        atomic_write_json(out / "run_info.json", run_info())
    t_start = time.perf_counter()
    stage = _StageTimer()
    pd = stage("pd_alone", lambda: _pd_alone(cfg, out, assemble_only))
    if pd_alone_only:
        return None
    pd_grid = pd["returns"].mean(-1)
    p_values, d_values, _ = _cells(cfg)
    groups = by_group(suite_regimes(cfg.regimes, cfg.dofs))
    runs, curves, devices, missing = [], {}, [], []
    for group, regimes in groups.items():
        done = _group_results(cfg, out, group, regimes, stage, show_progress, assemble_only)
        if done is None:
            missing.append(group)
            continue
        regimes, found, train_dir = done
        train_summary = json.loads((train_dir / "summary.json").read_text())
        devices.append(train_summary.get("device"))
        split = split_returns(found["returns"], len(regimes), cfg.seeds, cfg.eval["n_p"], cfg.eval["n_d"])
        extras = group_extras(cfg, regimes, found, pd)
        for i, (r, (grid, alone)) in enumerate(zip(regimes, split)):
            run = regime_run(r, grid, alone, pd_grid, p_values, d_values, train_summary["runs"][i], **extras[i])
            runs.append(run)
            curves[(r.name, r.dof)] = (train_dir / "metrics.parquet", i)
    summary = _summary(cfg, out, groups, runs, devices, missing, pd, stage.seconds)
    if cfg.run["plots"]:
        from jaxrl_hrc.studies.hrc import plots

        stage("plots", lambda: plots.plot_suite(out / "plots", summary, pd["returns"], curves))
    summary["wall_s"] = round(time.perf_counter() - t_start, 2)
    atomic_write_json(out / "hrc.json", summary)
    _say(f"wrote {out / 'hrc.json'} ({len(runs)} runs) in {summary['wall_s']:.1f} s")
    return summary
