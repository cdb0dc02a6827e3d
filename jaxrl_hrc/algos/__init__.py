"""Name -> algorithm module. Each module has STATIC_SCHEMA, HPARAM_SCHEMA, make_trainer."""

from __future__ import annotations

import importlib

_ALGORITHMS = {
    "random": "jaxrl_hrc.algos.random_policy",
    "qlearning": "jaxrl_hrc.algos.qlearning",
    "drrl": "jaxrl_hrc.algos.drrl.drrl",
    "idrrl": "jaxrl_hrc.algos.drrl.idrrl",
    "ppo": "jaxrl_hrc.algos.ppo",
    "dqn": "jaxrl_hrc.algos.dqn",
    "vqql": "jaxrl_hrc.algos.vqql",
    "evolution": "jaxrl_hrc.algos.evolution",
}


def algorithm_names() -> list[str]:
    return sorted(_ALGORITHMS)


def get_algorithm(name: str):
    """The module implementing algorithm ``name`` (imported on first use)."""
    return importlib.import_module(_ALGORITHMS[name])
