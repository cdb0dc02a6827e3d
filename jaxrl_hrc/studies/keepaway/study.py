"""``kind: keepaway``: García et al.'s §7 comparison, every variant x ``runs`` independent runs.

Order: (1) random play per run (VQQL's and 2SRL's experience, ``explore.hours``; its time
counts toward those methods' training time and its episodes toward their annealing);
(2) VQQL's codebooks and replay pass, 2SRL's ISQL trees on the host (scikit-learn);
(3) the benchmarks, CMAC-QL, VQQL and both 2SRL variants learning in lockstep for ``hours``
(one program: the server cycle vmapped over all their games; each run's learners fed by
``games_per_run`` games, and the ``single_game`` variants again as ``<name>_1game`` with §7's
one game per run, for the same number of cycles: 1 / games_per_run of the hours); (4) evolution for
``evolution.hours``. Writes ``curves.json`` (every run's curve), ``summary.json`` (the
summary format; ``final_return_mean`` is the mean episode duration in seconds over the last
``final_points`` curve points) and ``plots/fig13..fig17`` (``plots``).
"""

from __future__ import annotations

import datetime
import time
from pathlib import Path

import jax
import numpy as np

import envs_mjx
from jaxrl_hrc.engine.store.atomic import atomic_write_json
from jaxrl_hrc.engine.store.run_info import device_name, run_info
from jaxrl_hrc.studies.keepaway import evolve, learners, phases

SINGLE = "_1game"  # suffix of a TD variant rerun with §7's one game per run (``single_game``)


def _say(show: bool):
    return (lambda msg: print(f"[keepaway] {msg}", flush=True)) if show else None


def _run_info() -> dict:
    """Versions (scikit-learn too), device, git revision and the UTC date of the run."""
    info = run_info()
    try:
        import sklearn

        info["versions"]["scikit-learn"] = sklearn.__version__
    except ImportError:
        pass
    info["date"] = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    return info


def _stack(tree, runs: int):
    return jax.tree_util.tree_map(lambda x: np.broadcast_to(x, (runs,) + x.shape).copy(), tree)


def build_variants(env, params, cfg, key, say):
    """[(name, learner, lps, episodes already played, hours already played, prefix curve)]."""
    runs, hp = cfg["runs"], cfg["td"]
    a, g, an = hp["alpha"], hp["gamma"], hp["anneal"]
    n_act = env.n_keepers
    names = [v for v in cfg["variants"] if v != "evolution"]
    out, pre = [], None
    if any(v in names + cfg["single_game"] for v in ("vqql", "srl2_m5", "srl2_j48")):
        ex = cfg["explore"]
        key, k = jax.random.split(key)
        n_pts = max(1, round(cfg["curve_points"] * ex["hours"] / cfg["hours"]))
        buf, dsum, cnt, episodes, cycles = phases.explore(env, params, k, runs, ex["hours"], ex["capacity"], n_pts)
        hours_ex = dsum.shape[0] * cycles / phases.CYCLES_PER_HOUR
        pre = {"dsum": dsum, "cnt": cnt, "hours": hours_ex, "episodes": episodes}
        if say:
            say(
                f"random play: {hours_ex:.3f} h per run, tuples per keeper {np.asarray(buf['n']).min()}..{np.asarray(buf['n']).max()}"
            )
    zeros = np.zeros(runs, np.int64)
    made = {}  # a single-game rerun reuses its variant's codebooks / trees
    for name in names + [f"{n}{SINGLE}" for n in cfg["single_game"]]:
        base = name.removesuffix(SINGLE)
        if base in made:
            out.append((name, *made[base][1:]))
            continue
        if base in learners.BENCHMARKS:
            out.append((name, learners.benchmark(base, env.n_keepers, params), {}, zeros, 0.0, None))
        elif base == "cmac":
            c = cfg["cmac"]
            coder = learners.cmac_coder(env.n_keepers, env.n_takers, params.region_length, params.region_width, **c)
            lp = _stack(learners.cmac_init(coder, env.n_keepers, n_act), runs)
            out.append((name, learners.cmac(coder, n_act, a, g, an), lp, zeros, 0.0, None))
        elif base == "vqql":
            v = cfg["vqql"]
            key, k = jax.random.split(key)
            lp = phases.vqql_params(k, buf, v["n_centroids"], n_act, v["kmeans_iters"])
            learner = learners.vqql(a, g, an)
            if v["replay"]:
                lp = phases.replay(learner, lp, buf)
            out.append((name, learner, lp, pre["episodes"], pre["hours"], pre))
        else:
            kind = base.split("_")[1]
            lp, leaves = phases.srl2_params(buf, kind, n_act, cfg["srl2"], g, say)
            if say:
                say(f"{name}: leaves per tree {leaves.min()}..{leaves.max()}")
            out.append((name, learners.srl2(name, a, g, an), lp, pre["episodes"], pre["hours"], pre))
        made[base] = out[-1]
    return out


def curve(dsum, cnt, hours_per_point: float, offset_h: float, pre=None):
    """(hours [P], duration [R, P]) of one variant; NaN where a run ended no episode."""
    if pre is not None:
        dsum, cnt = np.concatenate([pre["dsum"], dsum]), np.concatenate([pre["cnt"], cnt])
        n_pre = pre["dsum"].shape[0]
        hours = np.concatenate(
            [
                np.arange(1, n_pre + 1) * pre["hours"] / n_pre,
                offset_h + np.arange(1, len(dsum) - n_pre + 1) * hours_per_point,
            ]
        )
    else:
        hours = offset_h + np.arange(1, len(dsum) + 1) * hours_per_point
    with np.errstate(invalid="ignore", divide="ignore"):
        return hours, (dsum / cnt).T, dsum.T, cnt.T


def summarize_runs(name: str, env_name: str, hours, dur, dsum, cnt, final_points: int, extra=None) -> dict:
    """One summary entry: final = episode-weighted mean over the last ``final_points`` points,
    initial = the first point, auc = the mean of a run's points."""
    fin = dsum[:, -final_points:].sum(1) / np.maximum(cnt[:, -final_points:].sum(1), 1)
    ini = dsum[:, 0] / np.maximum(cnt[:, 0], 1)  # the first curve point: where a curve starts
    auc = np.nanmean(dur, axis=1)
    sem = lambda x: float(np.std(x, ddof=1) / np.sqrt(len(x))) if len(x) > 1 else 0.0
    return {
        "variant": name,
        "env": env_name,
        "n_seeds": int(dur.shape[0]),
        "final_return_mean": float(np.mean(fin)),
        "final_return_sem": sem(fin),
        "auc_mean": float(np.mean(auc)),
        "auc_sem": sem(auc),
        "extra": {
            "initial_return_mean": float(np.mean(ini)),
            "final_return_sd": float(np.std(fin, ddof=1)) if len(fin) > 1 else 0.0,
            "hours_trained": float(hours[-1]),
            "episodes": int(cnt.sum()),
            "n_nan_flagged": 0,
            **(extra or {}),
        },
    }


def td_phase(env, params, cfg, key, variants, say):
    """The benchmarks and value-based variants in lockstep: (summary entries, curves, timing)."""
    runs, per = cfg["runs"], cfg["games_per_run"]
    cycles = phases.cycles_for(cfg["hours"] / per, cfg["curve_points"])  # per game
    pers = [1 if v[0].endswith(SINGLE) else per for v in variants]
    quads = [(v[1], v[2], v[3], p) for v, p in zip(variants, pers)]
    _, dsum, cnt, _, wall = phases.run_curves(
        env, params, key, quads, cfg["curve_points"], cycles, cfg["max_wall_s"], say
    )
    timing = {
        "td_phase": {
            "wall_s": wall,
            "cycles_per_game": int(dsum.shape[0] * cycles),
            "games": int(dsum.shape[1]),
            "games_per_run": per,
        }
    }
    entries, curves, start = [], {}, 0
    for (name, _, _, _, off, pre), p in zip(variants, pers):
        sl = slice(start, start + runs * p)
        start += runs * p
        by_run = lambda x, p=p: x.reshape(x.shape[0], -1, p).sum(-1)  # [points, runs]
        hpp = cycles * p / phases.CYCLES_PER_HOUR  # a run's hours of play per curve point
        hours, dur, ds, cn = curve(by_run(dsum[:, sl]), by_run(cnt[:, sl]), hpp, off, pre)
        curves[name] = {"hours": hours.tolist(), "duration": dur.tolist()}
        extra = {"games_per_run": p}
        entries.append(summarize_runs(name, env.name, hours, dur, ds, cn, cfg["final_points"], extra))
    return entries, curves, timing


def evolution_phase(env, params, cfg, key, say):
    """Evolutionary RL: (summary entry, curve, timing); one curve point per generation."""
    res = evolve.run_generations(env, params, cfg, key, cfg["runs"], cfg["evolution"]["hours"], say)
    hours, dur = res["hours"].mean(0), res["duration"]
    curve_ = {"hours": hours.tolist(), "duration": dur.tolist(), "hours_per_run": res["hours"].tolist()}
    extra = {"generations": res["generations"]}
    n_ep = res["episodes"]  # [runs, generations]: a generation's points weigh by its episodes
    entry = summarize_runs("evolution", env.name, hours, dur, dur * n_ep, n_ep, cfg["final_points"], extra)
    return entry, curve_, {"wall_s": res["wall_s"], "generations": res["generations"]}


def run(cfg: dict, out_dir, show_progress: bool = True) -> dict:
    """Run the study into ``out_dir``; returns the summary dict (the runner writes summary.json)."""
    t0 = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    say = _say(show_progress)
    env, params = envs_mjx.make("Keepaway", n_keepers=cfg["n_keepers"], n_takers=cfg["n_takers"])
    key = jax.random.PRNGKey(cfg["seed"])
    k_build, k_td, k_evo = jax.random.split(key, 3)
    variants = build_variants(env, params, cfg, k_build, say)
    entries, curves, timing = td_phase(env, params, cfg, k_td, variants, say) if variants else ([], {}, {})
    if "evolution" in cfg["variants"]:
        entry, curves["evolution"], timing["evolution"] = evolution_phase(env, params, cfg, k_evo, say)
        entries.append(entry)
    atomic_write_json(out / "curves.json", {"curves": curves, "timing": timing})
    atomic_write_json(out / "run_info.json", _run_info())
    atomic_write_json(out / "config.json", cfg)
    if cfg["plots"]:
        from jaxrl_hrc.studies.keepaway import plots

        plots.write_figures(curves, out / "plots")
    order = {v: i for i, v in enumerate(cfg["variants"] + [f"{n}{SINGLE}" for n in cfg["single_game"]])}
    entries.sort(key=lambda e: order[e["variant"]])
    wall = round(time.perf_counter() - t0, 3)
    return {"experiment": cfg["experiment"], "device": device_name(), "wall_s": wall, "timing": timing, "runs": entries}
