"""The collector of ``run_all.py``: raw benchmark files -> ``docs/results/benchmarks.json`` entries.

One function per workload reads its raw file(s) and returns its entry (or nothing when the file
is absent, so an entry keeps its old value); ``collect`` merges them over the old entries and
``table`` prints them.
"""

from __future__ import annotations

import json
from pathlib import Path


def _best(rows, impl=None, key="steps_per_s", **match):
    rows = [
        r
        for r in rows
        if (impl is None or r.get("impl") == impl) and all(r.get(k) == v for k, v in match.items()) and r.get(key)
    ]
    return max(rows, key=lambda r: r[key]) if rows else None


def _measured(raw_file: dict) -> dict:
    """The versions and date a raw file recorded where it was measured; files from before
    ``stamp`` say only their jax version, and the entry says so."""
    if "versions" in raw_file:
        return {"versions": raw_file["versions"], "date": raw_file.get("date")}
    jax_v = raw_file.get("jax") or raw_file.get("jax_version")
    return {
        "versions": {"jax": jax_v, "note": "only the jax version was recorded where this was measured"},
        "date": raw_file.get("date"),
    }  # None where not recorded either


def _pm(d: dict) -> str:
    """'mean ± s.e.' of an evaluation record, or '?' when it has none."""
    if d.get("eval_return_mean") is None:
        return "?"
    return f"{d['eval_return_mean']:.2f} ± {d.get('eval_return_sem', float('nan')):.2f}"


def _mountain_car_entries(load, entry) -> dict:
    """The Mountain Car env-steps entry, gymnax beside it, from mountain_car.json."""
    mc = load("mountain_car.json")
    if mc:
        ours = _best(mc["results"], "envs_mjx")
        peer = _best(mc["results"], "gymnax", batch=ours["batch"])

        def ratios(impl):
            return {
                r["batch"]: round(r["steps_per_s"] / p["steps_per_s"], 3)
                for r in mc["results"]
                if r["impl"] == impl
                for p in mc["results"]
                if p["impl"] == "gymnax" and p["batch"] == r["batch"]
            }

        # the other push form's rows, where the raw file has them: "compare" in files from before
        # push="auto" became the default, "gather" since
        others = "".join(
            f"; with push='{form}': {r}" for form in ("compare", "gather") if (r := ratios(f"envs_mjx_{form}"))
        )
        return {
            "mountain_car_env": dict(
                entry(
                    mc,
                    "mountain_car_env",
                    ours["batch"],
                    ours["steps_per_s"],
                    ours["compile_s"],
                    notes=f"MountainCar2D random actions, auto-reset; ours/gymnax by batch: {ratios('envs_mjx')}"
                    + others,
                    peer="gymnax MountainCar-v0",
                    peer_steps_per_s=peer and peer["steps_per_s"],
                ),
                device=mc["device"],
            )
        }
    return {}


def _swimmer_entries(load, entry) -> dict:
    """The Swimmer6 env-steps entry (the faster of the gauss/scalar and unrolled files)."""
    sw, swu = load("swimmer.json"), load("swimmer_unrolled.json")
    if sw:
        same_card = swu and swu["device"] == sw["device"]
        # run_all writes both files in one call; a swimmer_unrolled.json of another date is another run
        same_run = same_card and swu.get("date") == sw.get("date")
        src, ours = sw, _best(sw["results"], "jax_coulom", n_links=6)
        best_u = same_card and _best(swu["results"], "jax_coulom", n_links=6)
        if best_u and (not ours or best_u["steps_per_s"] > ours["steps_per_s"]):
            src, ours = swu, best_u
        peer = _best(sw["results"], "mjx_capsule")
        # a peer's figure counts only if measured in the same run as ours; else it is named in the notes
        apart = src is swu and not same_run and peer
        peer_note = (
            f"peer not measured in this run: MJX 6-link capsule swimmer {peer['steps_per_s']:.3g} at batch "
            f"{peer['batch']} in an earlier run on this card kind, raw/swimmer.json"
            if apart
            else f"peer: MJX 6-link capsule swimmer, 10 x 0.002 s per control step, batch {peer and peer['batch']}"
        )
        return {
            "swimmer6_env": dict(
                entry(
                    src,
                    "swimmer6_env",
                    ours["batch"],
                    ours["steps_per_s"],
                    ours["compile_s"],
                    notes=f"6-link Coulom swimmer control steps (0.02 s = 8 Euler substeps), solver {ours['solver']}; "
                    + peer_note,
                    peer=None if apart else "MJX 6-link swimmer",
                    peer_steps_per_s=None if apart else peer and peer["steps_per_s"],
                ),
                device=src["device"],
            )
        }
    return {}


def _ball_table_entries(load, entry) -> dict:
    """The BallTable env-steps entry from ball_table.json."""
    bt = load("ball_table.json")
    if bt:
        row = max(bt["rows"], key=lambda r: r["env_steps_per_s"])
        return {
            "ball_table_env": dict(
                entry(
                    bt,
                    "ball_table_env",
                    row["batch"],
                    row["env_steps_per_s"],
                    row["compile_plus_first_run_s"],
                    notes=f"random actions, physics {bt['physics']}",
                ),
                device=bt["device"],
            )
        }
    return {}


def _qlearning_entries(load, entry) -> dict:
    """The MC3D Q-learning agent-steps entry (lax.scan and fused rows, bandwidth share)."""
    bw = load("bandwidth.json")
    ql, qf = load("qlearning.json"), load("qlearning_fused.json")
    if ql and qf and qf["device"] == ql["device"]:
        ql = dict(ql, results=ql["results"] + qf["results"])
    check = (qf or {}).get("fused_check")
    ql = ql or qf
    if ql:
        row = _best(ql["results"], key="agent_steps_per_s")
        frac = None
        if bw and bw["device"] == ql["device"]:
            frac = row["implied_GBps_sector"] / bw["GBps"]
        impl = row.get("impl", "xla_scan")  # raw files before the fused kernel had only lax.scan rows
        fused = _best(ql["results"], "fused_pallas", key="agent_steps_per_s", n_seeds=row["n_seeds"])
        xla = _best(ql["results"], "xla_scan", key="agent_steps_per_s", n_seeds=row["n_seeds"], table_size=4096)
        vs = (
            (
                f"; fused/lax.scan at {row['n_seeds']} seeds, hashed 4,096: "
                f"{fused['agent_steps_per_s'] / xla['agent_steps_per_s']:.1f}x"
            )
            if fused and xla
            else ""
        )
        src = qf if qf and qf["device"] == ql["device"] and "versions" in qf else ql
        return {
            "qlearning_mc3d": dict(
                entry(
                    src,
                    "qlearning_mc3d",
                    row["n_seeds"],
                    row["agent_steps_per_s"],
                    row["compile_s"],
                    notes=f"{impl}, table_size={row['table_size']} ({'hashed' if row['hashed'] else 'dense'}), "
                    f"{row['bytes_per_agent_step']} bytes/agent-step (logical, 32-B sectors){vs}"
                    f"{f'; fused kernel vs its reference on this card: {check}' if check else ''}; scaling in raw/qlearning.json",
                    bytes_per_agent_step=row["bytes_per_agent_step"],
                    measured_bandwidth_GBps=bw and bw["GBps"],
                    fraction_of_bandwidth=frac,
                ),
                device=ql["device"],
            )
        }
    return {}


def _ppo_entries(load, entry) -> dict:
    """PPO against brax's PPO on the BallTable, from ppo_vs_brax.json."""
    pb = load("ppo_vs_brax.json")
    if pb and "ours" in pb:
        brax = pb.get("brax", {})
        return {
            "ppo_ball_table": dict(
                entry(
                    pb,
                    "ppo_ball_table",
                    pb.get("settings", {}).get("num_envs"),
                    pb["ours"]["steps_per_s"],
                    pb["ours"]["compile_s"],
                    notes=f"{pb['ours'].get('env_steps')} env steps each, settings {pb.get('settings')}; greedy return by the "
                    f"same evaluator: ours {_pm(pb['ours'])}, brax {_pm(brax)}; wall with compile: ours "
                    f"{pb['ours'].get('wall_s', float('nan')):.0f} s, brax {brax.get('wall_s', float('nan')):.0f} s; "
                    f"raw/ppo_vs_brax.json",
                    peer="brax ppo",
                    peer_steps_per_s=brax.get("steps_per_s"),
                ),
                device=pb.get("device"),
            )
        }
    return {}


def _idrrl_figures_entries(load, entry) -> dict:
    """The Curran et al. 2016 figure set's wall time (written by scripts/gpu/post_idrrl_figures.py)."""
    fig = load("idrrl_figures.json")  # written by scripts/gpu/post_idrrl_figures.py, not by a workload above
    if fig:
        on = {}
        for j in fig["jobs"]:
            on.setdefault(j.get("platform") or "?", []).append(j["name"])
        where = "; ".join(f"{len(v)} runs on {k}" for k, v in sorted(on.items()))
        return {
            "idrrl_figures": dict(
                entry(
                    fig,
                    "idrrl_figures",
                    max((r["n_seeds"] for r in fig["runs"]), default=None),
                    None,
                    None,
                    notes=f"Curran et al. 2016 figure set: wall time from the first run's start to the last run's end, "
                    f"{fig['n_finished']} of {fig['n_runs']} runs finished ({where}); unfinished {fig['unfinished']}; "
                    f"scripts/gpu/idrrl_figures.sh at {str(fig.get('git_revision'))[:7]}, raw/idrrl_figures.json",
                    wall_s=fig["first_start_to_last_end_s"],
                    n_runs=fig["n_runs"],
                    n_finished=fig["n_finished"],
                ),
                device=fig.get("device"),
            )
        }
    return {}


def collect(raw: Path, old: dict) -> list[dict]:
    from scripts.bench.learner_step_entries import learner_step_entries
    from scripts.bench.timing import entry as _entry

    def entry(src: dict, *a, **kw):  # versions and date of the machine that measured ``src``, not this one
        return {**_entry(*a, **kw), **_measured(src)}

    entries = {e["name"]: e for e in old.get("entries", [])}
    load = lambda name: json.loads((raw / name).read_text()) if (raw / name).exists() else None  # noqa: E731
    for collector in (
        _mountain_car_entries,
        _swimmer_entries,
        _ball_table_entries,
        _qlearning_entries,
        _ppo_entries,
        _idrrl_figures_entries,
    ):
        entries.update(collector(load, entry))
    ls = load("learner_step.json")
    if ls:
        entries.update({e["name"]: e for e in learner_step_entries(ls, entry)})
    return list(entries.values())


def table(entries) -> str:
    lines = [f"{'name':<18}{'device':<24}{'batch':>7}{'steps/s':>12}{'peer steps/s':>14}{'ratio':>7}"]
    for e in entries:
        peer = e.get("peer_steps_per_s")
        ratio = f"{e['steps_per_s'] / peer:.2f}" if peer and e["steps_per_s"] else "-"
        # a wall-time workload (the figure set) has no rate: its wall time stands in the rate's column
        rate = f"{e['steps_per_s']:.3e}" if e["steps_per_s"] is not None else f"{e.get('wall_s', '?')} s wall"
        lines.append(
            f"{e['name']:<18}{str(e['device'])[:23]:<24}{str(e['batch']):>7}{rate:>12}"
            f"{(f'{peer:.3e}' if peer else '-'):>14}{ratio:>7}"
        )
    return "\n".join(lines)
