"""Haslum 2019's experiment suite: regimes × DOF, P × D grid evaluation, curves, figures.

``regimes`` (§4.3), ``grid_eval`` (§5.1), ``curves`` (evaluation during training, Figs. 5.2,
5.4), ``summary`` (hrc.json entries), ``claims`` and ``stats`` (the thesis's claims checked),
``report`` (hrc.md), ``plots`` (Figs. 5.1–5.5 style), ``suite_config`` and ``suite``
(``run_suite``; the command is ``jaxrl-hrc run configs/hrc_suite.yaml``).
"""
