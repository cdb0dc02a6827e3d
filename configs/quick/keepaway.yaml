# Quick twin of configs/keepaway.yaml: every variant of García et al.'s §7 comparison on
# Keepaway 3 vs 2, 2 runs each, a few minutes of simulated play (CPU, under 3 minutes).
kind: keepaway
experiment: keepaway_quick
runs: 2
hours: 0.05
curve_points: 3
final_points: 1
explore: {hours: 0.02, capacity: 2000}
vqql: {n_centroids: 16, kmeans_iters: 20}
srl2: {iters: 3, min_samples_leaf: 5, max_leaf_nodes: 32}
evolution: {hours: 0.05, population: 6, n_elite: 2, episodes: 1}
