"""State representation learning from pixels (Ren et al. 2021 §2.2-2.3; the S-RL Toolbox's models).

- ``spec``: what fixes a model (objectives, embedded dimension, conv configuration, split,
  regularisation) and its config schema.
- ``encoders``: the conv encoder / decoder and the three conv configurations of §5.1.
- ``losses``: reconstruction, KL, forward, inverse, reward, robotic priors, l1 / l2.
- ``model``: the network and its total loss (combination and split models of §2.3).
- ``train``: the whole training as one jitted program, vmappable over seeds and datasets.
- ``encode``: frozen encoders; ``obs_wrappers``: envs observed through them (or as raw pixels).
- ``dataset``: pixel datasets collected by a random or a PPO policy.
"""
