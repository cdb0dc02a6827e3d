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
from jaxrl_hrc.studies.keepaway import evolve, learners, phases, play
from jaxrl_hrc.studies.keepaway.resume import Checkpoints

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


def make_learner(base: str, env, params, cfg) -> play.Learner:
    """The learner of variant ``base`` (a name of ``config.VARIANTS`` other than evolution)."""
    hp, n_act = cfg["td"], env.n_keepers
    a, g, an = hp["alpha"], hp["gamma"], hp["anneal"]
    if base in learners.BENCHMARKS:
        return learners.benchmark(base, env.n_keepers, params)
    if base == "cmac":
        coder = learners.cmac_coder(
            env.n_keepers, env.n_takers, params.region_length, params.region_width, **cfg["cmac"]
        )
        return learners.cmac(coder, n_act, a, g, an)
    if base == "vqql":
        return learners.vqql(a, g, an)
    return learners.srl2(base, a, g, an)


def _explore(env, params, cfg, key, say):
    ex = cfg["explore"]
    n_pts = max(1, round(cfg["curve_points"] * ex["hours"] / cfg["hours"]))
    buf, dsum, cnt, episodes, per_point = phases.explore(
        env, params, key, cfg["runs"], ex["hours"], ex["capacity"], n_pts, ex["games"]
    )
    hours_ex = dsum.shape[0] * per_point
    if say:
        n = np.asarray(buf["n"])
        say(f"random play: {hours_ex:.3f} h per run, tuples per keeper {n.min()}..{n.max()}")
    return buf, {"dsum": dsum, "cnt": cnt, "hours": hours_ex, "episodes": episodes}


def build_arrays(env, params, cfg, key, say):
    """[(name, lps, episodes already played, hours already played, prefix curve)] per variant."""
    runs, n_act = cfg["runs"], env.n_keepers
    names = [v for v in cfg["variants"] if v != "evolution"]
    buf, pre = None, None
    if any(v in names for v in ("vqql", "srl2_m5", "srl2_j48")):
        key, k = jax.random.split(key)
        buf, pre = _explore(env, params, cfg, k, say)
    zeros = np.zeros(runs, np.int64)
    made = {}  # a single-game rerun reuses its variant's codebooks / trees
    for name in names + [f"{n}{SINGLE}" for n in cfg["single_game"]]:
        base = name.removesuffix(SINGLE)
        if base in made:
            made[name] = (name, *made[base][1:])
        elif base in learners.BENCHMARKS:
            made[name] = (name, {}, zeros, 0.0, None)
        elif base == "cmac":
            c = cfg["cmac"]
            coder = learners.cmac_coder(env.n_keepers, env.n_takers, params.region_length, params.region_width, **c)
            made[name] = (name, _stack(learners.cmac_init(coder, env.n_keepers, n_act), runs), zeros, 0.0, None)
        elif base == "vqql":
            v = cfg["vqql"]
            key, k = jax.random.split(key)
            lp = phases.vqql_params(k, buf, v["n_centroids"], n_act, v["kmeans_iters"])
            if v["replay"]:
                lp = phases.replay(make_learner("vqql", env, params, cfg), lp, buf)
            made[name] = (name, lp, pre["episodes"], pre["hours"], pre)
        else:
            lp, leaves = phases.srl2_params(buf, base.split("_")[1], n_act, cfg["srl2"], cfg["td"]["gamma"], say)
            if say:
                say(f"{name}: leaves per tree {leaves.min()}..{leaves.max()}")
            made[name] = (name, lp, pre["episodes"], pre["hours"], pre)
    return list(made.values())


def build_variants(env, params, cfg, key, say, ck=None):
    """[(name, learner, lps, episodes already played, hours already played, prefix curve)];
    with checkpoints ``ck``, the arrays are built once and read back on a resumed run."""
    arrays = ck.load("build") if ck else None
    if arrays is None:
        arrays = build_arrays(env, params, cfg, key, say)
        if ck:
            ck.save("build", arrays)
    return [(n, make_learner(n.removesuffix(SINGLE), env, params, cfg), *rest) for n, *rest in arrays]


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


def td_results(env, cfg, variants, dsum, cnt, cycles: int, pers):
    """(summary entries, curves) of the value-based phase's points so far."""
    entries, curves, start, runs = [], {}, 0, cfg["runs"]
    for (name, _, _, _, off, pre), p in zip(variants, pers):
        sl = slice(start, start + runs * p)
        start += runs * p
        by_run = lambda x, p=p: x.reshape(x.shape[0], -1, p).sum(-1)  # [points, runs]
        hpp = cycles * p / phases.CYCLES_PER_HOUR  # a run's hours of play per curve point
        hours, dur, ds, cn = curve(by_run(dsum[:, sl]), by_run(cnt[:, sl]), hpp, off, pre)
        curves[name] = {"hours": hours.tolist(), "duration": dur.tolist()}
        extra = {"games_per_run": p}
        entries.append(summarize_runs(name, env.name, hours, dur, ds, cn, cfg["final_points"], extra))
    return entries, curves


def td_phase(env, params, cfg, key, variants, say, ck=None, partial=None):
    """The benchmarks and value-based variants in lockstep: (summary entries, curves, timing).

    With checkpoints ``ck`` a cut phase continues from its last curve point; ``partial``
    (entries, curves, timing) is called after every point (the results so far on disk)."""
    per = cfg["games_per_run"]
    cycles = phases.cycles_for(cfg["hours"] / per, cfg["curve_points"])  # per game
    pers = [1 if v[0].endswith(SINGLE) else per for v in variants]
    quads = [(v[1], v[2], v[3], p) for v, p in zip(variants, pers)]
    state = ck.load("td") if ck else None
    wall0 = state.pop("wall_s") if state else 0.0
    t0 = time.perf_counter()
    first = {}  # this call's first point (its compile included): the rate after it is the steady one

    def timing_of(dsum):
        wall = wall0 + time.perf_counter() - t0
        pts, n = int(dsum.shape[0]), int(dsum.shape[0] * cycles)
        out = {"wall_s": wall, "points": pts, "cycles_per_game": n, "games": int(dsum.shape[1]), "games_per_run": per}
        if "s" in first and pts > first["points"]:
            out["s_per_cycle"] = (time.perf_counter() - first["s"]) / ((pts - first["points"]) * cycles)
        return {"td_phase": out}

    def on_point(st):
        first.setdefault("s", time.perf_counter())
        first.setdefault("points", int(st["dsum"].shape[0]))
        if ck:
            ck.save("td", {**st, "wall_s": wall0 + time.perf_counter() - t0})
        if partial:
            partial(*td_results(env, cfg, variants, st["dsum"], st["cnt"], cycles, pers), timing_of(st["dsum"]))

    _, dsum, cnt, _, _ = phases.run_curves(
        env, params, key, quads, cfg["curve_points"], cycles, cfg["max_wall_s"], say, cfg["merge"], state, on_point
    )
    return (*td_results(env, cfg, variants, dsum, cnt, cycles, pers), timing_of(dsum))


def evolution_results(env, cfg, res: dict):
    """(summary entry, curve) of the generations so far (``evolve.run_generations``' points)."""
    hours, dur = res["hours"].mean(0), res["duration"]
    curve_ = {
        "hours": hours.tolist(),
        "duration": dur.tolist(),
        "elite_duration": res["elite"].tolist(),
        "hours_per_run": res["hours"].tolist(),
    }
    n_ep = res["episodes"]  # [runs, generations]: a generation's points weigh by its episodes
    el = res["elite"][:, -cfg["final_points"] :].mean(1)
    extra = {"generations": res["generations"], "elite_final_mean": float(el.mean())}
    entry = summarize_runs("evolution", env.name, hours, dur, dur * n_ep, n_ep, cfg["final_points"], extra)
    return entry, curve_


def evolution_phase(env, params, cfg, key, say, ck=None, partial=None):
    """Evolutionary RL: (summary entry, curve, timing); one curve point per generation."""
    state = ck.load("evolution") if ck else None
    wall0 = state.pop("wall_s") if state else 0.0
    t0 = time.perf_counter()

    def as_result(st):
        p = st["points"]
        stack = lambda x: np.stack(x, 1)
        res = {"hours": stack(p["h"]), "duration": stack(p["d"]), "elite": stack(p["elite"])}
        return {**res, "episodes": stack(p["n"]), "generations": len(p["h"])}

    def on_gen(st):
        wall = wall0 + time.perf_counter() - t0
        if ck:
            ck.save("evolution", {**st, "wall_s": wall})
        if partial:
            res = as_result(st)
            partial(*evolution_results(env, cfg, res), {"wall_s": wall, "generations": res["generations"]})

    res = evolve.run_generations(
        env, params, cfg, key, cfg["runs"], cfg["evolution"]["hours"], say, state=state, on_gen=on_gen
    )
    entry, curve_ = evolution_results(env, cfg, res)
    done = (
        bool(res["hours"][:, -1].min() >= cfg["evolution"]["hours"])
        or res["generations"] >= cfg["evolution"]["max_generations"]
    )
    timing = {"wall_s": wall0 + time.perf_counter() - t0, "generations": res["generations"], "complete": done}
    return entry, curve_, timing


def _summary(cfg, entries, timing, wall, partial: bool) -> dict:
    order = {v: i for i, v in enumerate(cfg["variants"] + [f"{n}{SINGLE}" for n in cfg["single_game"]])}
    runs = sorted(entries, key=lambda e: order[e["variant"]])
    out = {"experiment": cfg["experiment"], "device": device_name(), "wall_s": wall, "timing": timing, "runs": runs}
    return {**out, "partial": True} if partial else out


def run(cfg: dict, out_dir, show_progress: bool = True) -> dict:
    """Run the study into ``out_dir``; returns the summary dict (the runner writes summary.json).

    With ``resume`` (default), ``out_dir/checkpoint/`` holds each phase's state and a run cut
    short continues from it; ``summary.json`` and ``curves.json`` hold the results so far
    (``"partial": true``) after every curve point and generation."""
    t0 = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    say = _say(show_progress)
    ck = Checkpoints(out / "checkpoint", cfg) if cfg["resume"] else None
    env, params = envs_mjx.make("Keepaway", n_keepers=cfg["n_keepers"], n_takers=cfg["n_takers"])
    atomic_write_json(out / "run_info.json", _run_info())
    atomic_write_json(out / "config.json", cfg)
    key = jax.random.PRNGKey(cfg["seed"])
    k_build, k_td, k_evo = jax.random.split(key, 3)
    entries, curves, timing = [], {}, {}

    def write(new_entries, new_curves, new_timing, final=False):
        atomic_write_json(out / "curves.json", {"curves": {**curves, **new_curves}, "timing": {**timing, **new_timing}})
        wall = round(time.perf_counter() - t0, 3)
        summary = _summary(cfg, entries + new_entries, {**timing, **new_timing}, wall, not final)
        if not final:
            atomic_write_json(out / "summary.json", summary)
        return summary

    variants = build_variants(env, params, cfg, k_build, say, ck)
    if variants:
        done = ck.load("td_done") if ck else None
        if done is None:
            done = td_phase(env, params, cfg, k_td, variants, say, ck, write)
            if ck and done[2]["td_phase"]["points"] == cfg["curve_points"]:  # not when a cap cut it
                ck.save("td_done", done)
        entries, curves, timing = list(done[0]), dict(done[1]), dict(done[2])
    if "evolution" in cfg["variants"]:
        evo = lambda e, c, t: write([e], {"evolution": c}, {"evolution": t})
        entry, curves["evolution"], timing["evolution"] = evolution_phase(env, params, cfg, k_evo, say, ck, evo)
        entries.append(entry)
    cut = timing.get("td_phase", {}).get("points", cfg["curve_points"]) < cfg["curve_points"]
    cut = cut or not timing.get("evolution", {}).get("complete", True)
    summary = write([], {}, {}, final=not cut)  # a prefix stays "partial": the same command continues it
    if cfg["plots"]:
        from jaxrl_hrc.studies.keepaway import plots

        plots.write_figures(curves, out / "plots")
    return summary
