# García et al. §7: VQQL, CMAC-QL, 2SRL (M5-like and J48-like trees) and evolutionary RL on
# Keepaway 3 vs 2 in a 25 m x 25 m region, ten runs each, beside the framework's random,
# always-hold and hand-coded keepers. Settings of §7.1-§7.5 (the schema's defaults):
# gamma = 1, alpha = 0.125, greedy probability +0.0001 per episode from 0; 32 one-dimensional
# tilings per variable with Table 5's tiles; 64 centroids per keeper; J48 rewards in 88 classes;
# 100 networks 14-8-3 per keeper, 5 episodes each per generation, parents drawn from the 10 best
# (Table 3: the M best propagate their weights; M is not given).
# Training length: 50 hours of simulated play per run for the value-based methods (the span of
# Fig. 17, where evolution reaches about 12 s "after 50 hours"), 200 hours for evolution
# (Fig. 16, "14 seconds approximately after 200 hours").
kind: keepaway
experiment: keepaway
runs: 10
hours: 50.0
curve_points: 50
final_points: 5
explore: {hours: 2.0, capacity: 10000}
evolution: {hours: 200.0}
