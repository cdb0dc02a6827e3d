"""2SRL's first phase on the host: Iterative Smooth Q-Learning with scikit-learn trees
(García et al. §5.2, Fig. 7; §7.4), and the leaves as the second phase's discretisation.

For each keeper, from its random-play tuples T = <s, a, r, s', terminal> and for ``iters``
iterations: every tuple j gets the target
    c_j = (1 - α_isql) Q̂_{a_j}(s_j) + α_isql [r_j + γ (1 - terminal_j) max_a Q̂_a(s'_j)]
with Q̂^0 = 0 (so the first targets are the rewards), then one tree per action is fitted to
its tuples (one approximator per action, §7.4's second approach). Fig. 7's printed update
is garbled; this is the stochastic Q-learning update its text names, and ``α_isql = 1``
(the default) is plain fitted Q iteration, the targets of Smooth Value Iteration.

- ``m5`` (M5-like): ``DecisionTreeRegressor`` (squared error; constant leaves: scikit-learn
  has no M5 model tree with linear leaves); a leaf's value is its mean target.
- ``j48`` (J48-like): the targets discretised into ``n_classes`` (88, §7.4) equal-width
  classes over [min, max] of the iteration's targets, ``DecisionTreeClassifier`` with the
  entropy criterion (C4.5's information gain; no C4.5 confidence pruning, the size is
  bounded by ``min_samples_leaf`` and ``max_leaf_nodes`` instead); a leaf's value is the
  centre of its majority class.

``leaf_boxes`` turns a fitted tree into the axis-aligned box of each leaf (lo < x <= hi,
scikit-learn sends x <= threshold left), so the jitted learner finds a state's leaf with one
vectorised test (``learners.leaf_of``), and the Q table [L, A] of the second phase starts from
the leaf values (Figs. 9-10; column a from action a's tree, zeros below its leaf count).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

KINDS = ("m5", "j48")


@dataclass
class LeafModel:
    """One action's fitted approximator: its tree (None: a constant) and its leaves."""

    tree: object
    lo: np.ndarray  # [L, F]
    hi: np.ndarray  # [L, F]
    values: np.ndarray  # [L]
    node_leaf: np.ndarray  # int[n_nodes] leaf index of each node (-1 for split nodes)

    def predict(self, x):
        if self.tree is None:
            return np.full(len(x), self.values[0])
        return self.values[self.node_leaf[self.tree.apply(np.asarray(x, np.float32))]]


def leaf_boxes(tree, n_features: int):
    """(lo [L, F], hi [L, F], node -> leaf index) of a fitted scikit-learn tree, leaves in DFS order."""
    t = tree.tree_
    lo_all, hi_all, node_leaf = [], [], np.full(t.node_count, -1, np.int64)
    stack = [(0, np.full(n_features, -np.inf), np.full(n_features, np.inf))]
    while stack:
        node, lo, hi = stack.pop()
        left, right = t.children_left[node], t.children_right[node]
        if left < 0:
            node_leaf[node] = len(lo_all)
            lo_all.append(lo)
            hi_all.append(hi)
            continue
        f, thr = t.feature[node], t.threshold[node]
        hi_left, lo_right = hi.copy(), lo.copy()
        hi_left[f] = min(hi[f], thr)
        lo_right[f] = max(lo[f], thr)
        stack.append((right, lo_right, hi))  # popped after the left subtree
        stack.append((left, lo, hi_left))
    return np.stack(lo_all), np.stack(hi_all), node_leaf


def fit_leaf_model(kind: str, x, y, n_classes: int, min_samples_leaf: int, max_leaf_nodes: int, seed: int):
    """Fit one action's tree to states ``x`` [M, F] and targets ``y`` [M]."""
    from sklearn.tree import DecisionTreeClassifier, DecisionTreeRegressor

    f = x.shape[1]
    if len(y) < 2 * min_samples_leaf:  # too few tuples to split: one leaf, the mean target
        value = float(np.mean(y)) if len(y) else 0.0
        return LeafModel(None, np.full((1, f), -np.inf), np.full((1, f), np.inf), np.array([value]), np.zeros(1, int))
    opts = dict(min_samples_leaf=min_samples_leaf, max_leaf_nodes=max_leaf_nodes, random_state=seed)
    if kind == "m5":
        tree = DecisionTreeRegressor(**opts).fit(x, y)
        leaf_value = lambda node: tree.tree_.value[node, 0, 0]
    elif kind == "j48":
        lo, hi = float(np.min(y)), float(np.max(y))
        width = (hi - lo) / n_classes if hi > lo else 1.0
        labels = np.clip(((y - lo) / width).astype(np.int64), 0, n_classes - 1)
        tree = DecisionTreeClassifier(criterion="entropy", **opts).fit(x, labels)
        centres = lo + (tree.classes_ + 0.5) * width
        leaf_value = lambda node: centres[np.argmax(tree.tree_.value[node, 0])]
    else:
        raise ValueError(f"tree kind {kind!r}: allowed {', '.join(KINDS)}")
    lo_b, hi_b, node_leaf = leaf_boxes(tree, f)
    leaves = np.flatnonzero(node_leaf >= 0)
    values = np.empty(len(leaves))
    values[node_leaf[leaves]] = [leaf_value(n) for n in leaves]
    return LeafModel(tree, lo_b, hi_b, values, node_leaf)


def isql(tuples: dict, n_actions: int, kind: str, iters: int, alpha: float, gamma: float, **tree_opts):
    """Iterative Smooth Q-Learning on one keeper's tuples: the last iteration's [LeafModel] per action."""
    s, a, r = tuples["s"], tuples["a"], tuples["r"].astype(np.float64)
    s_next, cont = tuples["s2"], 1.0 - tuples["terminal"].astype(np.float64)
    models = None
    for it in range(iters):
        if models is None:
            target = r
        else:
            q_s2 = np.stack([m.predict(s_next) for m in models], axis=1)
            q_sa = np.zeros(len(r))
            for i, m in enumerate(models):
                sel = a == i
                q_sa[sel] = m.predict(s[sel]) if np.any(sel) else 0.0
            target = (1.0 - alpha) * q_sa + alpha * (r + gamma * cont * q_s2.max(axis=1))
        models = [fit_leaf_model(kind, s[a == i], target[a == i], seed=it, **tree_opts) for i in range(n_actions)]
    return models


def floor32(v):
    """The largest float32 <= ``v`` (float64): a float32 x is <= v exactly when x <= floor32(v),
    so the jitted float32 leaf test agrees with scikit-learn's float32-vs-float64 threshold test."""
    v = np.asarray(v, np.float64)
    f = v.astype(np.float32)
    return np.where(f > v, np.nextafter(f, np.float32(-np.inf)), f)


def table_arrays(models, max_leaves: int, n_features: int):
    """(lo, hi [A, L, F] float32, q [L, A]) padded to ``max_leaves`` leaves (empty boxes, zero values)."""
    n_actions = len(models)
    lo = np.full((n_actions, max_leaves, n_features), np.inf)
    hi = np.full((n_actions, max_leaves, n_features), -np.inf)
    q = np.zeros((max_leaves, n_actions))
    for i, m in enumerate(models):
        n = len(m.values)
        if n > max_leaves:
            raise ValueError(f"a tree has {n} leaves, more than max_leaf_nodes={max_leaves}")
        lo[i, :n], hi[i, :n], q[:n, i] = m.lo, m.hi, m.values
    return floor32(lo), floor32(hi), q
