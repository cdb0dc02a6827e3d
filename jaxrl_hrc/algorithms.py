"""Name -> algorithm module. Each module has STATIC_SCHEMA, HPARAM_SCHEMA, make_trainer."""
from __future__ import annotations

import importlib

_ALGORITHMS = {
    "random": "jaxrl_hrc.random_policy",
    "qlearning": "jaxrl_hrc.qlearning",
    "ppo": "jaxrl_hrc.ppo",
}


def algorithm_names() -> list[str]:
    return sorted(_ALGORITHMS)


def get_algorithm(name: str):
    """The module implementing algorithm ``name`` (imported on first use)."""
    return importlib.import_module(_ALGORITHMS[name])
