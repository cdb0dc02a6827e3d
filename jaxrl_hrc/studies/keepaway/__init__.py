"""García et al.'s §7 comparison on Keepaway 3 vs 2 (``kind: keepaway``).

``play`` (keepers learning independently, per-keeper SMDP decision points, vmapped games),
``learners`` (benchmarks, CMAC-QL, VQQL, 2SRL's MDQL, the random-play recorder), ``trees``
(2SRL's ISQL with scikit-learn on the host), ``evolve`` (evolutionary RL), ``phases`` and
``study`` (the run), ``config`` (the schema), ``plots`` (Figs. 13-17).
"""
