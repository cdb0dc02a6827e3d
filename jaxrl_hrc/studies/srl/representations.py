"""Train the SRL models of one table value and score them (Ren et al. 2021 §4.1-4.2).

The SRL seeds of one value train in one program (``vmap`` over keys, one dataset). The
metrics use the first ``metrics.max_samples`` images of the value's dataset: GTC per
ground-truth variable (eq. 15), GTC_mean (eq. 16) and KNN-MSE (eq. 13), averaged over SRL
seeds (the states centred first: the same distances, computed without float32 cancellation).
Throughput is images through the encoder in training steps per second of the compiled
program (compile time apart).
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

from jaxrl_hrc import metrics as srl_metrics
from jaxrl_hrc.srl.encode import embed_dataset
from jaxrl_hrc.srl.model import SRLNet
from jaxrl_hrc.srl.spec import SRLSpec
from jaxrl_hrc.srl.train import SRLParams, layout, make_srl_train, param_count
from jaxrl_hrc.studies.srl.data import device_dataset

_COMPILED = {}  # (spec, data shapes, n_actions, seeds) -> compiled training (values sharing a model)


def _compiled(spec: SRLSpec, dev: dict, n_actions: int, keys):
    shapes = tuple((k, v.shape, str(v.dtype)) for k, v in sorted(dev.items()))
    cache_key = (spec, shapes, n_actions, keys.shape[0])
    if cache_key not in _COMPILED:
        if len(_COMPILED) > 8:
            _COMPILED.clear()
        image_shape = tuple(dev["obs"].shape[1:])
        train = make_srl_train(spec, image_shape, n_actions, int(dev["index"].shape[0]))
        _COMPILED[cache_key] = jax.jit(jax.vmap(train, in_axes=(0, None))).lower(keys, dev).compile()
    return _COMPILED[cache_key]


def train_models(spec: SRLSpec, data: dict, n_actions: int, seeds: int, seed0: int = 0):
    """(net, [SRLParams per seed], history (numpy, leading seed axis), timing dict)."""
    image_shape = tuple(data["obs"].shape[1:])
    n_tr = int(data["index"].shape[0])
    keys = jnp.stack([jax.random.PRNGKey(seed0 + i) for i in range(seeds)])
    dev = device_dataset(data)
    t0 = time.perf_counter()
    run = _compiled(spec, dev, n_actions, keys)
    t1 = time.perf_counter()
    srl, hist = run(keys, dev)
    jax.block_until_ready(srl)
    t2 = time.perf_counter()
    images = seeds * spec.epochs * layout(spec, n_tr).images_per_epoch
    timing = {
        "compile_s": round(t1 - t0, 2),
        "train_s": round(t2 - t1, 3),
        "images_per_s": round(images / (t2 - t1), 1),
        "images_trained": images,
    }
    per_seed = [jax.tree_util.tree_map(lambda x, i=i: x[i], srl) for i in range(seeds)]
    return SRLNet(spec, image_shape, n_actions), per_seed, jax.device_get(hist), timing


def score(net: SRLNet, srls: list[SRLParams], data: dict, knn_k: int, max_samples: int) -> dict:
    """GTC [k], GTC_mean and KNN-MSE of the learned states, mean over SRL seeds."""
    n = min(max_samples, data["obs"].shape[0])
    images, gt = jnp.asarray(data["obs"][:n]), jnp.asarray(data["ground_truth"][:n])
    gtcs, knns = [], []
    for srl in srls:
        # centred: distances and correlations are unchanged, but knn_mse's |a|^2 + |b|^2 - 2ab in
        # float32 no longer cancels away the small differences between states far from the origin
        z = embed_dataset(net, srl, images)
        z = z - jnp.mean(z, 0)
        gtcs.append(np.asarray(srl_metrics.gtc(z, gt)))
        knns.append(float(srl_metrics.knn_mse(z, gt, k=knn_k)))
    gtc = np.mean(gtcs, 0)
    return {"gtc": gtc.tolist(), "gtc_mean": float(gtc.mean()), "knn_mse": float(np.mean(knns)), "n_samples": n}


def history_figures(hist: dict, srls: list[SRLParams]) -> dict:
    """Loss summaries of the SRL training (seed means) and the model size."""
    return {
        "train_loss_last": float(np.mean(hist["train_loss"][:, -1])),
        "val_loss_best": float(np.mean(np.min(hist["val_loss"], 1))),
        "best_epoch_mean": float(np.mean(hist["best_epoch"])),
        "terms_last": {k: float(np.mean(v)) for k, v in hist["terms"].items()},
        "param_count": param_count(srls[0].params),
    }
