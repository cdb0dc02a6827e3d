"""The ``kind: keepaway`` config: García et al.'s §7 comparison on Keepaway N vs M.

::

    kind: keepaway
    experiment: keepaway
    runs: 10                     # learning curves per method (§7: ten)
    variants: [random, always_hold, hand_coded, cmac, vqql, srl2_m5, srl2_j48, evolution]
    hours: 50.0                  # simulated play per run of the TD methods and benchmarks
    games_per_run: 1             # games feeding each run's three learners at once (§7: one)
    merge: sum                   # how those games' updates combine (play.shared)
    td: {alpha: 0.125, gamma: 1.0, anneal: 0.0001}             # §7.1, the value-based methods
    cmac: {n_tilings: 32, tiles_center: 6, tiles_dist: 11, tiles_angle: 18}   # §7.3, Table 5
    explore: {hours: 0.5, capacity: 20000}      # random play for VQQL and 2SRL
    vqql: {n_centroids: 64}                     # §7.2
    srl2: {iters: 10, n_classes: 88}            # §7.4
    evolution: {hours: 200.0, population: 100, episodes: 5, hidden: 8}        # §7.5

Every error is a one-line ``ConfigError`` naming the dotted key and the allowed values.
"""

from __future__ import annotations

from jaxrl_hrc.core.schema import ConfigError, Field, validate
from jaxrl_hrc.studies.keepaway.evolve import SELECTIONS
from jaxrl_hrc.studies.keepaway.play import MERGES

VARIANTS = ("random", "always_hold", "hand_coded", "cmac", "vqql", "srl2_m5", "srl2_j48", "evolution")
TD = ("cmac", "vqql", "srl2_m5", "srl2_j48")
TOP = {
    "kind": Field(str, "keepaway", choices=("keepaway",), doc="config kind (jaxrl_hrc.engine.runner)"),
    "experiment": Field(str, "keepaway"),
    "description": Field(str, ""),
    "runs": Field(int, 10, min=1, max=100_000, doc="independent runs (learning curves) per variant"),
    "seed": Field(int, 0, min=0, max=2**31 - 1, doc="PRNGKey of the whole study"),
    "n_keepers": Field(int, 3, min=2, max=11),
    "n_takers": Field(int, 2, min=1, max=11),
    "variants": Field(list, list(VARIANTS), item_type=str),
    "hours": Field(float, 50.0, min=1e-4, doc="simulated play per run (TD methods, benchmarks)"),
    "curve_points": Field(int, 50, min=1, doc="points of each learning curve (equal training time)"),
    "final_points": Field(int, 5, min=1, doc="last curve points averaged into final_return_mean"),
    "max_wall_s": Field(float, 0.0, min=0.0, doc="stop the TD phase after the curve point that passes it; 0: none"),
    "games_per_run": Field(
        int, 1, min=1, max=4096, doc="parallel games feeding each run's learners (1: §7's single game)"
    ),
    "merge": Field(str, "sum", choices=MERGES, doc="how a run's games' updates combine (play.shared; moot at 1 game)"),
    "single_game": Field(list, [], item_type=str, doc="TD variants rerun as <name>_1game with one game per run"),
    "plots": Field(bool, True),
    "resume": Field(bool, True, doc="keep each phase's state in OUT/checkpoint/ and continue a cut run from it"),
    "td": Field(dict, {}, doc="alpha, gamma, anneal of the value-based methods (§7.1)"),
    "cmac": Field(dict, {}),
    "explore": Field(dict, {}),
    "vqql": Field(dict, {}),
    "srl2": Field(dict, {}),
    "evolution": Field(dict, {}),
}
SECTIONS = {
    "td": {
        "alpha": Field(float, 0.125, min=0.0, doc="step size α (§7.1)"),
        "gamma": Field(float, 1.0, min=0.0, max=1.0, doc="discount γ (§7.1)"),
        "anneal": Field(float, 1e-4, min=0.0, max=1.0, doc="greedy probability gained per episode (§7.1)"),
    },
    "cmac": {
        "n_tilings": Field(int, 32, min=1, doc="1-D tilings per variable (§7.3)"),
        "tiles_center": Field(int, 6, min=1, doc="tiles per tiling, distances to the centre (Table 5)"),
        "tiles_dist": Field(int, 11, min=1, doc="tiles per tiling, other distances (Table 5)"),
        "tiles_angle": Field(int, 18, min=1, doc="tiles per tiling, angles (Table 5)"),
    },
    "explore": {
        "hours": Field(float, 0.5, min=1e-4, doc="random play per run gathered for VQQL and 2SRL"),
        "capacity": Field(int, 20_000, min=16, doc="tuples kept per keeper"),
        "games": Field(int, 1, min=1, max=4096, doc="independent games sharing each run's random play"),
    },
    "vqql": {
        "n_centroids": Field(int, 64, min=1, doc="quantiser size per keeper (§7.2: 64)"),
        "kmeans_iters": Field(int, 100, min=1),
        "replay": Field(bool, True, doc="one Q-learning pass over the random-play tuples (Table 1 step 4)"),
    },
    "srl2": {
        "iters": Field(int, 10, min=1, doc="ISQL iterations"),
        "alpha": Field(float, 1.0, min=0.0, max=1.0, doc="ISQL target step (1: fitted Q iteration)"),
        "n_classes": Field(int, 88, min=2, doc="J48 target classes (§7.4: 88)"),
        "min_samples_leaf": Field(int, 20, min=1),
        "max_leaf_nodes": Field(int, 256, min=2, doc="leaves per tree = rows of the Q table"),
    },
    "evolution": {
        "hours": Field(float, 200.0, min=1e-4, doc="simulated play per run (§7.5: 200 hours)"),
        "population": Field(int, 100, min=2, doc="individuals per keeper (§7.5: 100)"),
        "episodes": Field(int, 5, min=1, doc="episodes per individual and generation (§7.5: 5)"),
        "hidden": Field(int, 8, min=1, doc="hidden units (§7.5: 8)"),
        "n_elite": Field(int, 10, min=1, doc="best individuals kept unchanged"),
        "selection": Field(
            str, "elite", choices=SELECTIONS, doc="parents: elite (the M best, Table 3), proportional, chain"
        ),
        "init_std": Field(float, 1.0, min=0.0),
        "sigma_soft": Field(float, 0.05, min=0.0),
        "sigma_strong": Field(float, 0.5, min=0.0),
        "p_strong": Field(float, 0.1, min=0.0, max=1.0),
        "max_generations": Field(int, 100_000, min=1),
        "max_wall_s": Field(float, 0.0, min=0.0, doc="stop after the generation that passes it; 0: none"),
    },
}


def parse(raw) -> dict:
    """Validated config dict with every default filled in (``ConfigError`` on bad input)."""
    cfg = validate("", raw, TOP, owner="kind 'keepaway'")
    for name, schema in SECTIONS.items():
        cfg[name] = validate(name, cfg[name], schema)
    for i, v in enumerate(cfg["variants"]):
        if v not in VARIANTS:
            raise ConfigError(f"variants.{i}: {v!r} is not allowed; allowed: {', '.join(VARIANTS)}")
    if not cfg["variants"] or len(set(cfg["variants"])) != len(cfg["variants"]):
        raise ConfigError(f"variants: expected distinct names from {', '.join(VARIANTS)}, got {cfg['variants']}")
    for i, v in enumerate(cfg["single_game"]):
        if v not in TD or v not in cfg["variants"]:
            allowed = ", ".join(x for x in TD if x in cfg["variants"]) or "(none: no TD variant)"
            raise ConfigError(f"single_game.{i}: {v!r} is not allowed; allowed: {allowed}")
    if cfg["final_points"] > cfg["curve_points"]:
        raise ConfigError(
            f"final_points: expected at most curve_points={cfg['curve_points']}, got {cfg['final_points']}"
        )
    ev = cfg["evolution"]
    if ev["n_elite"] >= ev["population"]:
        raise ConfigError(f"evolution.n_elite: expected fewer than population={ev['population']}, got {ev['n_elite']}")
    return cfg
