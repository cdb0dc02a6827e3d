"""SRL training as one jitted program (Ren et al. 2021 §5: 80 / 20 split, 30 epochs, the
model with the lowest validation loss kept).

``train = make_srl_train(spec, image_shape, n_actions, n_transitions)`` gives
``train(key, data) -> (SRLParams, history)``: the shuffle, the train / validation split,
every epoch's Adam steps (``lax.scan`` over minibatches) and validation pass, and the
best-epoch selection all run inside it, so ``jax.vmap(train, in_axes=(0, None))`` trains
several seeds on one dataset and ``in_axes=(0, 0)`` several datasets at once.

As in the S-RL Toolbox, the split is by minibatch of transitions (t, t+1), the last
incomplete minibatch is dropped, and validation steps never update the weights. The
validation loss is computed with the BatchNorm running averages (evaluation mode), the mode
the frozen encoder is used in afterwards.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
import optax
from flax import struct

from jaxrl_hrc.srl.model import SRLNet, init_model, loss_fn
from jaxrl_hrc.srl.spec import SRLSpec


@struct.dataclass
class SRLParams:
    params: dict
    batch_stats: dict


@dataclass(frozen=True)
class Layout:
    n_train_batches: int
    n_val_batches: int
    batch_size: int

    @property
    def images_per_epoch(self) -> int:
        """Images the encoder sees in one epoch's training steps (two frames per transition)."""
        return 2 * self.n_train_batches * self.batch_size


def layout(spec: SRLSpec, n_transitions: int) -> Layout:
    """Minibatches for ``n_transitions``; ``ValueError`` when there are too few."""
    n_batches = n_transitions // spec.batch_size
    n_val = int(round(spec.val_fraction * n_batches))
    if spec.val_fraction > 0 and n_val == 0 and n_batches >= 2:
        n_val = 1
    if n_batches - n_val < 1 or (spec.val_fraction > 0 and n_val < 1):
        raise ValueError(
            f"srl.batch_size: {n_transitions} transitions make {n_batches} minibatches of "
            f"{spec.batch_size}; need at least one for training and one for validation"
        )
    return Layout(n_batches - n_val, n_val, spec.batch_size)


def valid_transitions(episode_start) -> np.ndarray:
    """Indices t with o_t+1 in the same episode (``episode_start`` [N] bool; host side)."""
    starts = np.asarray(episode_start, bool)
    return np.nonzero(~starts[1:])[0].astype(np.int32)


def _minibatch(data, idx):
    return {
        "obs": data["obs"][idx],
        "next_obs": data["obs"][idx + 1],
        "action": data["action"][idx],
        "reward": data["reward"][idx],
    }


def make_srl_train(spec: SRLSpec, image_shape, n_actions: int, n_transitions: int):
    """``train(key, data) -> (SRLParams, history)``.

    ``data``: ``obs`` uint8 [N, H, W, C], ``action`` int32 [N], ``reward`` float32 [N]
    (received after ``action``), ``index`` int32 [n_transitions] (``valid_transitions``).
    ``history``: ``train_loss`` [epochs], ``val_loss`` [epochs], ``best_epoch`` [], and the
    unweighted objective values of the last epoch's training steps (``terms``).
    """
    net = SRLNet(spec, tuple(image_shape), n_actions)
    lay = layout(spec, n_transitions)
    tx = optax.adam(spec.lr)
    b = spec.batch_size
    grad_fn = jax.value_and_grad(lambda p, s, batch, k: loss_fn(net, p, s, batch, k, True), has_aux=True)

    def sgd_step(carry, inputs):
        params, stats, opt_state, data = carry
        idx, k = inputs
        (loss, (terms, stats)), grads = grad_fn(params, stats, _minibatch(data, idx), k)
        upd, opt_state = tx.update(grads, opt_state, params)
        return (optax.apply_updates(params, upd), stats, opt_state, data), (loss, terms)

    def val_step(carry, idx):
        params, stats, data, k = carry
        loss, _ = loss_fn(net, params, stats, _minibatch(data, idx), k, False)
        return carry, loss

    def train(key, data):
        k_init, k_split, k_epochs = jax.random.split(key, 3)
        params, stats = init_model(net, k_init)
        perm = jax.random.permutation(k_split, data["index"])
        train_idx = perm[: lay.n_train_batches * b]
        val_idx = perm[lay.n_train_batches * b : (lay.n_train_batches + lay.n_val_batches) * b]
        val_idx = val_idx.reshape(lay.n_val_batches, b)

        def epoch(carry, k):
            params, stats, opt_state, best, best_loss, best_epoch, i = carry
            k_perm, k_steps, k_val = jax.random.split(k, 3)
            order = jax.random.permutation(k_perm, train_idx).reshape(lay.n_train_batches, b)
            keys = jax.random.split(k_steps, lay.n_train_batches)
            (params, stats, opt_state, _), (losses, terms) = jax.lax.scan(
                sgd_step, (params, stats, opt_state, data), (order, keys)
            )
            if lay.n_val_batches:
                _, vl = jax.lax.scan(val_step, (params, stats, data, k_val), val_idx)
                val_loss = jnp.mean(vl)
            else:
                val_loss = jnp.mean(losses)
            better = val_loss < best_loss
            pick = lambda new, old: jnp.where(better, new, old)
            best = jax.tree_util.tree_map(pick, SRLParams(params, stats), best)
            best_epoch = jnp.where(better, i, best_epoch)
            out = (jnp.mean(losses), val_loss, jax.tree_util.tree_map(jnp.mean, terms))
            return (params, stats, opt_state, best, jnp.minimum(val_loss, best_loss), best_epoch, i + 1), out

        init = (params, stats, tx.init(params), SRLParams(params, stats), jnp.inf, jnp.int32(0), jnp.int32(0))
        carry, (tl, vl, terms) = jax.lax.scan(epoch, init, jax.random.split(k_epochs, spec.epochs))
        history = {
            "train_loss": tl,
            "val_loss": vl,
            "best_epoch": carry[5],
            "terms": jax.tree_util.tree_map(lambda x: x[-1], terms),
        }
        return carry[3], history

    return train


def param_count(tree) -> int:
    """Number of scalars in a params tree."""
    return int(sum(np.prod(x.shape) for x in jax.tree_util.tree_leaves(tree)))
