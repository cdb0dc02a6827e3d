"""Tile-coded learners with many env steps fused into one GPU kernel (``backend: fused``).

``program`` (the generic step: env lanes, stages, ε-greedy, TD update, IDRRL's transfer rule and
Q-value reuse, episode log), ``launch`` (the Pallas kernel scaffold and its plain-JAX reference),
``envs`` (Mountain Car and the swimmer as lanes; their steps in ``step`` and ``swimmer``),
``trainer`` (the Trainers the engine runs for qlearning, DRRL and IDRRL), ``coverage`` (what the
kernel covers), ``spec`` (counter-based RNG; the layout of ``mountain_car``'s benchmark API).
"""
