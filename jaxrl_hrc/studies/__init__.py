"""Paper studies: whole experiments with their own config schema, run by ``jaxrl-hrc run``.

``STUDIES`` maps a config's ``kind`` to the module that parses and runs it. Each module
names ``parse(raw) -> cfg`` (validates before anything compiles, ``ConfigError`` on bad
input) and ``run(cfg, out_dir, show_progress) -> summary dict`` (the summary format of
``docs/guide/results.md``); the runner writes ``OUT/summary.json`` and holds the lock.
"""

from __future__ import annotations

import importlib

# kind -> (module, parse function, run function)
STUDIES = {
    "hrc_suite": ("jaxrl_hrc.studies.hrc.suite_config", "parse_suite", "jaxrl_hrc.studies.hrc.suite", "run_suite"),
    "srl": ("jaxrl_hrc.studies.srl.config", "parse_srl_study", "jaxrl_hrc.studies.srl.study", "run_srl_study"),
    "keepaway": ("jaxrl_hrc.studies.keepaway.config", "parse", "jaxrl_hrc.studies.keepaway.study", "run"),
}


def study_functions(kind: str):
    """(parse, run) of the study of ``kind``, imported on first use."""
    parse_mod, parse_name, run_mod, run_name = STUDIES[kind]
    parse = getattr(importlib.import_module(parse_mod), parse_name)
    run = getattr(importlib.import_module(run_mod), run_name)
    return parse, run
