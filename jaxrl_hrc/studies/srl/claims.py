"""The paper's findings (Ren et al. 2021 §5.1, §5.3, §5.4, §6), checked against one table's runs.

Each check returns ``{"claim", "holds": True | False | None, "why"}``; ``None`` when the runs
do not contain what the claim needs (say, one task only). The tests behind each verdict:

- network (§5.1): "effects of the network configuration are not consistent across
  environments" holds when the configurations' order by final reward differs between tasks.
- dimension (§5.3): "a small state dimension learns faster on a simple task" holds on the
  first task (the 1D one) when the mean auc (mean reward over all training episodes) of the
  dimensions <= the ground-truth dimension k exceeds that of the dimensions >= 10 k by more
  than the two standard errors combined; "a harder task needs a large enough dimension" holds
  on the last task when the final reward of every dimension < k is below that of every
  dimension >= k; "above a threshold no effect" holds on a task when the final rewards of the
  dimensions >= k all lie within two combined standard errors of each other.
- sample quality (§5.4): "random-policy datasets are the most stable" holds when, on every
  task, the random dataset's RL results have the smallest spread over seeds; "effects of
  sample quality are not consistent across environments" holds when the samplings' order by
  final reward differs between tasks.
- every table (§6): "GTC_mean is a good indicator of RL performance" holds when the Spearman
  correlation between GTC_mean and the final reward over the table's learned representations
  (all tasks) is at least 0.5.
"""

from __future__ import annotations

import math

import numpy as np

AXIS = {"network": "conv_config", "dimension": "state_dim", "sample_quality": "sampling"}


def _learned(runs, algo=None):
    return [r for r in runs if r["extra"].get("input") == "srl" and (algo is None or r["extra"]["algo"] == algo)]


def _by_task(runs) -> dict:
    out = {}
    for r in runs:
        out.setdefault(r["env"], []).append(r)
    return out


def _fmt(r, axis):
    return f"{r['extra'][axis]}: {r['final_return_mean']:.1f} ± {r['final_return_sem']:.1f}"


def _order_differs(runs, axis, claim) -> dict:
    tasks = _by_task(runs)
    if len(tasks) < 2:
        return {"claim": claim, "holds": None, "why": "needs two tasks"}
    orders = {
        t: [str(r["extra"][axis]) for r in sorted(rs, key=lambda r: -r["final_return_mean"])] for t, rs in tasks.items()
    }
    differs = len({tuple(o) for o in orders.values()}) > 1
    why = "; ".join(f"{t} order by final reward: {' > '.join(o)}" for t, o in orders.items())
    return {"claim": claim, "holds": differs, "why": why}


def _spearman(x, y) -> float:
    rx, ry = np.argsort(np.argsort(x)), np.argsort(np.argsort(y))
    if np.std(rx) == 0 or np.std(ry) == 0:
        return math.nan
    return float(np.corrcoef(rx, ry)[0, 1])


def gtc_indicator(runs) -> dict:
    claim = "GTC_mean is a good indicator of RL performance (§6)"
    rs = [r for r in _learned(runs) if math.isfinite(r["final_return_mean"])]
    if len(rs) < 3:
        return {"claim": claim, "holds": None, "why": "needs three learned representations"}
    rho = _spearman([r["extra"]["gtc_mean"] for r in rs], [r["final_return_mean"] for r in rs])
    holds = None if math.isnan(rho) else rho >= 0.5
    return {
        "claim": claim,
        "holds": holds,
        "why": f"Spearman rho(GTC_mean, final reward) = {rho:.2f} over {len(rs)} runs",
    }


def _separated(a, b) -> bool:
    """Mean of ``a`` above mean of ``b`` by more than their combined standard error."""
    return a[0] - b[0] > math.hypot(a[1], b[1])


def _pool(rs, key):
    m = np.array([r[f"{key}_mean"] for r in rs])
    s = np.array([r[f"{key}_sem"] for r in rs])
    return float(m.mean()), float(np.sqrt(np.sum(s**2)) / len(rs))


def dimension_claims(runs) -> list[dict]:
    out = []
    for algo in sorted({r["extra"]["algo"] for r in _learned(runs)}):
        tasks = _by_task(_learned(runs, algo))
        names = list(tasks)
        first, last = tasks[names[0]], tasks[names[-1]]
        k1 = len(first[0]["extra"]["gtc"])
        small = [r for r in first if r["extra"]["state_dim"] <= k1]
        large = [r for r in first if r["extra"]["state_dim"] >= 10 * k1]
        claim = f"{algo}: a small state dimension learns faster on the simple task {names[0]} (§5.3)"
        if small and large:
            a, b = _pool(small, "auc"), _pool(large, "auc")
            out.append(
                {
                    "claim": claim,
                    "holds": _separated(a, b),
                    "why": f"auc of dims <= {k1}: {a[0]:.1f} ± {a[1]:.1f}; dims >= {10 * k1}: {b[0]:.1f} ± {b[1]:.1f}",
                }
            )
        else:
            out.append({"claim": claim, "holds": None, "why": f"needs dims <= {k1} and >= {10 * k1}"})
        k2 = len(last[0]["extra"]["gtc"])
        below = [r for r in last if r["extra"]["state_dim"] < k2]
        above = [r for r in last if r["extra"]["state_dim"] >= k2]
        claim = f"{algo}: the harder task {names[-1]} needs a state dimension >= its {k2} ground-truth variables (§5.3)"
        if below and above and len(tasks) > 1:
            holds = max(r["final_return_mean"] for r in below) < min(r["final_return_mean"] for r in above)
            why = "final reward " + "; ".join(
                _fmt(r, "state_dim") for r in sorted(last, key=lambda r: r["extra"]["state_dim"])
            )
            out.append({"claim": claim, "holds": holds, "why": why})
        else:
            out.append({"claim": claim, "holds": None, "why": f"needs a second task with dims below and above {k2}"})
        for name, rs in tasks.items():
            k = len(rs[0]["extra"]["gtc"])
            above = [r for r in rs if r["extra"]["state_dim"] >= k]
            claim = f"{algo}: on {name}, dimensions above the threshold ({k}) make no difference (§5.3)"
            if len(above) < 2:
                out.append({"claim": claim, "holds": None, "why": f"needs two dims >= {k}"})
                continue
            hi = max(above, key=lambda r: r["final_return_mean"])
            lo = min(above, key=lambda r: r["final_return_mean"])
            holds = hi["final_return_mean"] - lo["final_return_mean"] <= 2 * math.hypot(
                hi["final_return_sem"], lo["final_return_sem"]
            )
            out.append(
                {
                    "claim": claim,
                    "holds": holds,
                    "why": f"highest {_fmt(hi, 'state_dim')}, lowest {_fmt(lo, 'state_dim')}",
                }
            )
    return out


def sample_claims(runs) -> list[dict]:
    out = []
    for algo in sorted({r["extra"]["algo"] for r in _learned(runs)}):
        tasks = _by_task(_learned(runs, algo))
        claim = f"{algo}: datasets of the random policy give the most stable RL results (§5.4)"
        verdicts, why = [], []
        for name, rs in tasks.items():
            spread = {r["extra"]["sampling"]: float(np.std(r["extra"]["final_per_seed"])) for r in rs}
            if "random" not in spread or len(spread) < 2:
                continue
            verdicts.append(spread["random"] <= min(spread.values()))
            why.append(f"{name} seed std: " + ", ".join(f"{k} {v:.1f}" for k, v in spread.items()))
        out.append(
            {
                "claim": claim,
                "holds": all(verdicts) if verdicts else None,
                "why": "; ".join(why) or "needs random and another sampling",
            }
        )
        out.append(
            _order_differs(
                _learned(runs, algo),
                "sampling",
                f"{algo}: effects of sample quality are not consistent across environments (§5.4)",
            )
        )
    return out


def network_claims(runs) -> list[dict]:
    return [
        _order_differs(
            _learned(runs, a),
            "conv_config",
            f"{a}: effects of the network configuration are not consistent across environments (§5.1)",
        )
        for a in sorted({r["extra"]["algo"] for r in _learned(runs)})
    ]


def table_claims(table: str, runs: list[dict]) -> list[dict]:
    """The findings of ``table`` plus the GTC_mean indicator, each with its verdict."""
    specific = {"network": network_claims, "dimension": dimension_claims, "sample_quality": sample_claims}[table](runs)
    return [*specific, gtc_indicator(runs)]
