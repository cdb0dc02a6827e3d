"""Name -> algorithm module. Each module has STATIC_SCHEMA, HPARAM_SCHEMA, make_trainer."""
from __future__ import annotations

import importlib

_ALGORITHMS = {
    "random": "jaxrl_hrc.random_policy",
    "qlearning": "jaxrl_hrc.qlearning",
    "drrl": "jaxrl_hrc.idrrl_drrl",
    "idrrl": "jaxrl_hrc.idrrl",
    "ppo": "jaxrl_hrc.ppo",
    "vqql": "jaxrl_hrc.vqql",
    "evolution": "jaxrl_hrc.evolution",
}


def algorithm_names() -> list[str]:
    return sorted(_ALGORITHMS)


def get_algorithm(name: str):
    """The module implementing algorithm ``name`` (imported on first use)."""
    return importlib.import_module(_ALGORITHMS[name])
