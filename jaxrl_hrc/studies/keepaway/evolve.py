"""Evolutionary RL on Keepaway (García et al. §6.2, Table 3, §7.5): a population per keeper.

Each keeper k of a run evolves its own population of ``population`` (100) networks with
14 inputs (the 13 state variables scaled to [-1, 1] by Table 5's intervals, and the last
action a / 2, 0 at an episode's start), 8 tanh hidden units and 3 outputs, acting by the
highest output (``jaxrl_hrc.algos.evolution.Policy``). In a generation, individual i of
every keeper's population plays game i: ``episodes`` (5) episodes, all the games of all runs
in one ``vmap``. An individual's fitness is the sum of the rewards it accrued (the time from
each of its decisions to its next one or to the episode's end, §7.5), over its episodes,
divided by their number.

Next generation (Table 3 step 3), per keeper: the ``n_elite`` (M) best are kept; the rest
are children of parents drawn with probability proportional to fitness (§7.5: "the
cumulative reward ... determines the probability that an individual will be selected";
rewards are durations, so never negative), each given the soft and the strong mutation of
``jaxrl_hrc.algos.evolution`` (every weight + N(0, σ_soft²); with probability p_strong
+ N(0, σ_strong²)). Where the parents come from:

- ``elite`` (default): the M best only. Table 3 (selection of the M best, then correlation
  of the M best and mutation of the N - M others) and §6.2 ("the M best individual solutions
  propagate their weights to the rest of the population") leave no other parents, and §7.5's
  proportional choice applies among them. On 1 run x 12 generations (CPU, two seeds) it
  reached a population mean of 9.6 and 8.6 s against 7.8 and 7.1 s for ``proportional``;
- ``proportional``: the whole population (§7.5's sentence read alone; its parents' weights
  are nearly uniform, as durations of 4-10 s differ little);
- ``chain``: ``jaxrl_hrc.algos.evolution.evolve``'s chain correlation of the elite.

Training time is the play of every individual: a generation adds the cycles of all its
games. A generation's curve point is the mean duration of all the episodes it played.
"""

from __future__ import annotations

import time
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from envs_mjx.keepaway import features
from jaxrl_hrc.algos.evolution import Policy, evolve
from jaxrl_hrc.studies.keepaway import play

SELECTIONS = ("proportional", "elite", "chain")


def make_policy(env, params, hidden: int) -> Policy:
    low, high = features.feature_bounds(env.n_keepers, env.n_takers, params.region_length, params.region_width)
    return Policy(env.n_features + 1, hidden, env.n_keepers, "scalar", tuple(low), tuple(high))


def network_learner(policy: Policy) -> play.Learner:
    """Keeper k plays network ``lp["theta"][k]``; its rewards add up in ``lp["fit"][k]``."""

    def act(lp, k, key, obs, last, explore):
        return policy.act(lp["theta"][k], obs, last)

    def learn(lp, k, s, a, r, s2, terminal, mask):
        return {**lp, "fit": lp["fit"].at[k].add(jnp.where(mask, r, 0.0))}

    return play.Learner("evolution", act, learn)


def proportional(key, population, fitness, n_elite: int, hp, pool: int | None = None):
    """Keep the ``n_elite`` best; the rest: mutated copies of parents drawn with probability
    proportional to fitness from the ``pool`` best (default: the whole population)."""
    n, p = population.shape
    order = jnp.argsort(-fitness)
    elite = population[order[:n_elite]]
    k_pick, k_soft, k_mask, k_strong = jax.random.split(key, 4)
    cand = order[: pool or n]
    w = jnp.maximum(fitness[cand], 0.0) + 1e-9
    parents = cand[jax.random.choice(k_pick, len(cand), (n - n_elite,), p=w / jnp.sum(w))]
    shape = (n - n_elite, p)
    soft = hp["sigma_soft"] * jax.random.normal(k_soft, shape, population.dtype)
    strong_on = jax.random.uniform(k_mask, shape) < hp["p_strong"]
    strong = jnp.where(strong_on, hp["sigma_strong"] * jax.random.normal(k_strong, shape, population.dtype), 0.0)
    return jnp.concatenate([elite, population[parents] + soft + strong])


def make_generation(env, params, policy: Policy, n_games: int, episodes: int):
    """jit(key, theta [G, N, P]) -> (fitness [G, N], summed durations [G], episodes [G], cycles [G])."""
    learner = network_learner(policy)
    cap = episodes * int(params.max_cycles)

    def cycle(carry):
        games, lps, dsum, key, t = carry
        key, k = jax.random.split(key)
        keys = jax.random.split(k, n_games)
        step = jax.vmap(lambda kk, g, lp: play.game_cycle(env, params, learner, kk, g, lp))
        g2, lp2, ended, duration = step(keys, games, lps)
        live = games.episodes < episodes
        keep = lambda new, old: jax.tree_util.tree_map(
            lambda a, b: jnp.where(live.reshape(live.shape + (1,) * (a.ndim - 1)), a, b), new, old
        )
        dsum = dsum + jnp.where(live & ended, duration, 0.0)
        return keep(g2, games), keep(lp2, lps), dsum, key, t + 1

    @jax.jit
    def generation(key, theta):
        k_games, k_run = jax.random.split(key)
        games = play.new_games(env, params, k_games, n_games)
        lps = {"theta": theta, "fit": jnp.zeros(theta.shape[:2], theta.dtype)}
        init = (games, lps, jnp.zeros((n_games,), theta.dtype), k_run, jnp.zeros((), jnp.int32))
        cond = lambda c: jnp.any(c[0].episodes < episodes) & (c[4] < cap)
        games, lps, dsum, _, _ = jax.lax.while_loop(cond, cycle, init)
        n_ep = jnp.minimum(games.episodes, episodes)
        return lps["fit"] / jnp.maximum(n_ep, 1)[:, None], dsum, n_ep, games.cycles

    return generation


def make_evolve(n_elite: int, selection: str):
    """jit(key, pop [R, N, I, P], fitness [R, N, I], hp) -> next pop, per run and keeper."""
    if selection not in SELECTIONS:
        raise ValueError(f"selection {selection!r}: allowed {', '.join(SELECTIONS)}")
    ops = {"proportional": proportional, "elite": partial(proportional, pool=n_elite), "chain": evolve}
    op = ops[selection]

    @jax.jit
    def step(key, pop, fitness, hp):
        r, n = pop.shape[:2]
        keys = jax.random.split(key, r * n).reshape(r, n, -1)
        one = lambda k, p, f: op(k, p, f, n_elite, hp)
        return jax.vmap(jax.vmap(one))(keys, pop, fitness)

    return step


def init_population(key, runs: int, n_keepers: int, population: int, policy: Policy, init_std: float):
    return init_std * jax.random.normal(key, (runs, n_keepers, population, policy.n_params))


def to_games(pop):
    """[R, N, I, P] -> [R * I, N, P]: game r * I + i pairs individual i of every keeper of run r."""
    r, n, i, p = pop.shape
    return jnp.transpose(pop, (0, 2, 1, 3)).reshape(r * i, n, p)


def fitness_of(fit, runs: int, population: int):
    """[R * I, N] -> [R, N, I]."""
    n = fit.shape[-1]
    return jnp.transpose(fit.reshape(runs, population, n), (0, 2, 1))


def run_generations(env, params, cfg: dict, key, runs: int, hours: float, progress=None, state=None, on_gen=None):
    """Evolve until every run has played ``hours`` (or ``max_generations``, or ``max_wall_s``
    of wall time, compiles included); one curve point per generation.

    Besides the population's mean duration, ``elite`` is the mean duration of the games
    0 .. n_elite - 1, where the M best of the generation before play together (``to_games``
    pairs individual i of every keeper; the elite come first): the selected networks on
    fresh episodes, free of the selection's optimism. ``state`` (what ``on_gen`` was given
    after a generation) continues a cut run.
    """
    ev = cfg["evolution"]
    policy = make_policy(env, params, ev["hidden"])
    pop_n, n_el = ev["population"], ev["n_elite"]
    gen = make_generation(env, params, policy, runs * pop_n, ev["episodes"])
    step = make_evolve(n_el, ev["selection"])
    hp = {k: jnp.asarray(ev[k], jnp.float32) for k in ("sigma_soft", "sigma_strong", "p_strong")}
    if state is None:
        k_init, key = jax.random.split(key)
        pop = init_population(k_init, runs, env.n_keepers, pop_n, policy, ev["init_std"])
        state = {"pop": pop, "key": key, "hours": np.zeros(runs), "points": {"h": [], "d": [], "n": [], "elite": []}}
    pop, key, hours_done, pts = state["pop"], state["key"], np.array(state["hours"]), state["points"]
    t0, first = time.perf_counter(), len(pts["h"])
    for g in range(first, ev["max_generations"]):
        if hours_done.min() >= hours or (
            ev["max_wall_s"] and g > first and time.perf_counter() - t0 > ev["max_wall_s"]
        ):
            break
        key, k_gen, k_evo = jax.random.split(key, 3)
        fit, dsum, n_ep, cycles = gen(k_gen, to_games(pop))
        pop = step(k_evo, pop, fitness_of(fit, runs, pop_n), hp)
        dsum, n_ep, cycles = (np.asarray(x).reshape(runs, pop_n) for x in (dsum, n_ep, cycles))
        hours_done += cycles.sum(1) * float(params.seconds_per_cycle) / 3600.0
        pts["h"].append(hours_done.copy())
        pts["d"].append(dsum.sum(1) / np.maximum(n_ep.sum(1), 1))
        pts["n"].append(n_ep.sum(1))
        pts["elite"].append(dsum[:, :n_el].sum(1) / np.maximum(n_ep[:, :n_el].sum(1), 1))
        if on_gen:
            on_gen({"pop": pop, "key": key, "hours": hours_done, "points": pts})
        if progress:
            progress(
                f"evolution generation {g + 1}: {hours_done.mean():.2f} h, {pts['d'][-1].mean():.2f} s "
                f"(elite {pts['elite'][-1].mean():.2f} s)"
            )
    return {
        "hours": np.stack(pts["h"], 1),
        "duration": np.stack(pts["d"], 1),
        "elite": np.stack(pts["elite"], 1),
        "episodes": np.stack(pts["n"], 1),
        "generations": len(pts["h"]),
        "wall_s": time.perf_counter() - t0,
    }
