"""The SRL network (encoder, decoder, model heads) and its total loss (Ren et al. 2021 §2.2-2.3).

Heads follow the S-RL Toolbox's ``forward_inverse`` models (Raffin et al. 2018): the forward
model predicts the state change, s_t+1 = s_t + W [s_t, onehot(a_t)]; the inverse model is
one linear layer from [s_t, s_t+1] to action logits; the reward model an MLP (32, 16, ReLU)
from [s_t, onehot(a_t), s_t+1] to two reward classes. A VAE encoder has a second dense head
for log-variances; its state is the mean. Observations o_t and o_t+1 go through the encoder
in one batch of 2B (so BatchNorm sees both frames, as the toolbox's two calls in train mode do).
"""

from __future__ import annotations

import flax.linen as nn
import jax
import jax.numpy as jnp

from jaxrl_hrc.srl import losses
from jaxrl_hrc.srl.encoders import CONV_CONFIGS, ConvDecoder, ConvTrunk
from jaxrl_hrc.srl.spec import SRLSpec


class SRLNet(nn.Module):
    spec: SRLSpec
    image_shape: tuple  # (H, W, C)
    n_actions: int

    def setup(self):
        widths = CONV_CONFIGS[self.spec.conv_config]
        self.trunk = ConvTrunk(widths)
        self.state_head = nn.Dense(self.spec.state_dim)
        if self.spec.reconstruction == "vae":
            self.logvar_head = nn.Dense(self.spec.state_dim)
        if self.spec.reconstruction:
            self.decoder = ConvDecoder(widths, tuple(self.image_shape))
        objs = self.spec.objectives
        if "forward" in objs:
            self.forward_net = nn.Dense(self._dims("forward"))
        if "inverse" in objs:
            self.inverse_net = nn.Dense(self.n_actions)
        if "reward" in objs:
            self.reward_net = nn.Sequential([nn.Dense(32), nn.relu, nn.Dense(16), nn.relu, nn.Dense(2)])

    def _dims(self, name):
        sl = self.spec.slice_of(name)
        return sl.stop - sl.start

    def __call__(self, x, train: bool = False):
        """States [B, d] of float images [B, H, W, C] (the VAE's mean)."""
        return self.state_head(self.trunk(x, train))

    def encode_dist(self, x, train: bool):
        h = self.trunk(x, train)
        return self.state_head(h), self.logvar_head(h)

    def decode(self, z, train: bool):
        return self.decoder(z, train)

    def forward_model(self, s, a_onehot):
        return s + self.forward_net(jnp.concatenate([s, a_onehot], -1))

    def inverse_model(self, s, s_next):
        return self.inverse_net(jnp.concatenate([s, s_next], -1))

    def reward_model(self, s, a_onehot, s_next):
        return self.reward_net(jnp.concatenate([s, a_onehot, s_next], -1))


def to_float(images):
    """uint8 images -> float32 in [0, 1]."""
    return jnp.asarray(images, jnp.float32) / 255.0


def _encode_pair(net, spec, obs2, key, train):
    """Encode the stacked frames [2B, ...]; returns (states, inputs seen by the encoder, aux)."""
    aux = {}
    x = obs2
    if spec.reconstruction == "dae":
        x = obs2 + spec.dae_noise * jax.random.normal(key, obs2.shape, obs2.dtype)
    if spec.reconstruction == "vae":
        mu, logvar = net.encode_dist(x, train)
        aux.update(mu=mu, logvar=logvar)
        return mu, aux
    return net(x, train), aux


def _terms(net, spec: SRLSpec, batch, key, train: bool) -> dict:
    """Unweighted objective values of one minibatch (called inside ``SRLNet.apply``)."""
    b = batch["obs"].shape[0]
    obs2 = jnp.concatenate([to_float(batch["obs"]), to_float(batch["next_obs"])])
    k_noise, k_z = jax.random.split(key)
    states, aux = _encode_pair(net, spec, obs2, k_noise, train)
    s, s_next = states[:b], states[b:]
    onehot = jax.nn.one_hot(batch["action"], net.n_actions, dtype=states.dtype)
    out = {}
    rec = spec.reconstruction
    if rec:
        sl = spec.slice_of(rec)
        z = states[:, sl]
        if rec == "vae":
            mu, logvar = aux["mu"][:, sl], aux["logvar"][:, sl]
            z = mu + jnp.exp(0.5 * logvar) * jax.random.normal(k_z, mu.shape, mu.dtype) if train else mu
            out["kl"] = spec.vae_beta * 2.0 * losses.kl_standard_normal(mu, logvar)
        # both frames, as the toolbox's autoEncoderLoss: mse(o_t) + mse(o_t+1) = 2 * mean over 2B
        out[rec] = 2.0 * losses.mse(net.decode(z, train), obs2)
    for name in ("forward", "inverse", "reward", "priors"):
        if name not in spec.objectives:
            continue
        sl = spec.slice_of(name)
        si, sn = s[:, sl], s_next[:, sl]
        if name == "forward":
            out[name] = losses.mse(net.forward_model(si, onehot), sn)
        elif name == "inverse":
            out[name] = losses.cross_entropy(net.inverse_model(si, sn), batch["action"])
        elif name == "reward":
            out[name] = losses.cross_entropy(net.reward_model(si, onehot, sn), losses.reward_class(batch["reward"]))
        else:
            out.update(losses.robotic_priors(si, sn, batch["action"], batch["reward"]))
    return out


PRIOR_TERMS = ("temporal_coherence", "causality", "proportionality", "repeatability")


def total_loss(spec: SRLSpec, terms: dict, params) -> jnp.ndarray:
    """Eq. 10 weighted sum plus the eq. 17 regularisation of the weights."""
    total = 0.0
    for name, value in terms.items():
        owner = "priors" if name in PRIOR_TERMS else ("vae" if name == "kl" else name)
        total = total + spec.weight(owner) * value
    if spec.l1:
        total = total + spec.l1 * losses.l1_penalty(params)
    if spec.l2:
        total = total + spec.l2 * losses.l2_penalty(params)
    return total


def loss_fn(net: SRLNet, params, batch_stats, batch, key, train: bool = True):
    """(total loss, (terms, new batch_stats)) of one minibatch.

    ``batch``: ``obs``, ``next_obs`` uint8 [B, H, W, C], ``action`` int [B], ``reward`` [B]
    (the reward received on the transition t -> t+1).
    """
    variables = {"params": params, "batch_stats": batch_stats}
    if train:
        terms, upd = net.apply(variables, net.spec, batch, key, True, method=_terms, mutable=["batch_stats"])
        new_stats = upd["batch_stats"]
    else:
        terms, new_stats = net.apply(variables, net.spec, batch, key, False, method=_terms), batch_stats
    return total_loss(net.spec, terms, params), (terms, new_stats)


def init_model(net: SRLNet, key):
    """(params, batch_stats) of ``net`` for its image shape."""
    batch = {
        "obs": jnp.zeros((2, *net.image_shape), jnp.uint8),
        "next_obs": jnp.zeros((2, *net.image_shape), jnp.uint8),
        "action": jnp.zeros((2,), jnp.int32),
        "reward": jnp.zeros((2,), jnp.float32),
    }
    variables = net.init(key, net.spec, batch, key, False, method=_terms)
    return variables["params"], variables["batch_stats"]
