"""The two programs of a fused ``Program``: the Pallas kernel and its plain-JAX reference.

Both are ``launch(state, hp, envp, logs) -> (state, logs)``: ``prog.steps`` steps of
``fused.program.block_step`` for every seed of ``state`` (a ``FusedState``), with ``hp`` =
float32[4] (α, γ, ε, reuse shift), ``envp`` the env params vector (``fused.envs.vector_of``) and
``logs`` the ``prog.n_logs`` flat log arrays (per seed ``cap`` rows; the switch records
``n_stages - 1``). The kernel runs one program per block of ``prog.block`` seeds, the table in
HBM (masked loads, atomic adds), the log rows written by masked stores, everything else in
registers; under ``vmap`` (the engine's batch of learners) Pallas' batching rule adds a grid
axis, so one launch runs every learner. The kernel must equal the reference in Pallas'
interpreter: integers exactly, floats to rounding (``tests/algos/test_fused_staged.py``).
"""

from __future__ import annotations

import functools
import warnings
from typing import NamedTuple

import jax
import jax.numpy as jnp

from jaxrl_hrc.algos.fused.envs import env_dict
from jaxrl_hrc.algos.fused.program import Lanes, Memory, Program, block_step, lanes_of, n_vectors


class FusedState(NamedTuple):
    """Every seed's state between launches: the table float32[S, F, A], the lanes (leading
    axis S) and the step counter (the RNG counter, uint32[])."""

    weights: jax.Array
    lanes: Lanes
    counter: jax.Array


def _atomic_add(w_ref, interpret: bool, idx, v, m):
    """Masked atomic add of ``v`` at ``idx`` [B, T]. Pallas' interpreter has neither masked
    atomics nor atomics with repeated indices (it writes ``w[idx] + v``, so of two lanes at one
    slot only the last counts; a shared table's tilings may meet): there each lane is its own
    add and masked-off lanes add 0.0 (w + 0.0 = w)."""
    from jax.experimental.pallas import triton as pltr

    if not interpret:  # Triton's verifier wants the mask in the value's shape ([B, 1] masks broadcast)
        pltr.atomic_add(w_ref, (idx,), v, mask=None if m is None else jnp.broadcast_to(m, v.shape))
        return
    v = v if m is None else jnp.where(m, v, jnp.float32(0.0))
    for t in range(idx.shape[1]):  # seeds of a block own disjoint rows: no repeats within a lane
        pltr.atomic_add(w_ref, (idx[:, t],), v[:, t])


def _kernel_body(prog: Program, interpret: bool):
    """The Pallas kernel. Refs: hp, envp, counter, table, q, tiles, the lanes' vectors, the
    logs (inputs), then the table, q, tiles, vectors and logs (outputs; table and logs aliased)."""
    from jax.experimental import pallas as pl
    from jax.experimental.pallas import triton as pltr

    B, n_vec, n_log = prog.block, n_vectors(prog), prog.n_logs

    def kernel(*refs):
        hp_ref, env_ref, counter_ref, _, q_in, tiles_in = refs[:6]
        vec_in = refs[6 : 6 + n_vec]
        outs = refs[6 + n_vec + n_log :]
        w_ref, q_out, tiles_out = outs[:3]
        vec_out, log_refs = outs[3 : 3 + n_vec], outs[3 + n_vec :]
        hp = tuple(hp_ref[i] for i in range(4))
        p = env_dict(prog.env.fields, [env_ref[i] for i in range(len(prog.env.fields))])
        counter0 = counter_ref[0]
        seed = pl.program_id(0) * B + jax.lax.broadcasted_iota(jnp.int32, (B,), 0)
        mem = Memory(
            gather=lambda idx, m: pltr.load(w_ref.at[idx], mask=m, other=0.0),
            add=functools.partial(_atomic_add, w_ref, interpret),
            put=lambda i, idx, v, m: pltr.store(log_refs[i].at[idx], v, mask=m),
        )
        b = lanes_of(prog, [r[...] for r in vec_in], q_in[...], tiles_in[...])
        b = jax.lax.fori_loop(
            0, prog.steps, lambda i, b: block_step(prog, seed, b, counter0 + i.astype(jnp.uint32), mem, hp, p), b
        )
        q_out[...] = b.q
        tiles_out[...] = b.tiles
        for r, x in zip(vec_out, b.vectors()):
            r[...] = x

    return kernel


def launch_kernel(prog: Program, interpret: bool = False):
    """``launch`` as one Pallas (Triton) kernel; ``interpret``: in Pallas' interpreter (CPU)."""
    from jax.experimental import pallas as pl
    from jax.experimental.pallas import triton as pltr

    S, B, T, Ap = prog.n_seeds, prog.block, prog.tile_width, prog.padded_actions
    n_vec, n_env = n_vectors(prog), len(prog.env.fields)
    kernel = _kernel_body(prog, interpret)
    full = lambda shape: pl.BlockSpec(shape, lambda i: (0,) * len(shape))
    vec_spec = pl.BlockSpec((B,), lambda i: (i,))
    mat_spec = lambda width: pl.BlockSpec((B, width), lambda i: (i, 0))

    def launch(st: FusedState, hp, envp, logs):
        w = st.weights.reshape(-1)
        vecs = st.lanes.vectors()
        tensors = [w, st.lanes.q, st.lanes.tiles] + vecs + list(logs)
        specs = [full(w.shape), mat_spec(Ap), mat_spec(T)] + [vec_spec] * n_vec + [full(x.shape) for x in logs]
        n_in = 6 + n_vec
        aliases = {3: 0, **{n_in + j: 3 + n_vec + j for j in range(len(logs))}}
        out = pl.pallas_call(
            kernel,
            out_shape=[jax.ShapeDtypeStruct(x.shape, x.dtype) for x in tensors],
            grid=(S // B,),
            in_specs=[full((4,)), full((n_env,)), full((1,))] + specs,
            out_specs=specs,
            input_output_aliases=aliases,
            compiler_params=pltr.CompilerParams(num_warps=prog.num_warps, num_stages=1),
            interpret=interpret,
            name="fused_learner",
        )(hp, envp, st.counter[None], *tensors)
        w, q, tiles, *rest = out
        lanes = lanes_of(prog, rest[:n_vec], q, tiles)
        return FusedState(w.reshape(st.weights.shape), lanes, st.counter + jnp.uint32(prog.steps)), tuple(rest[n_vec:])

    return launch


def launch_reference(prog: Program):
    """``launch`` in plain JAX (a ``lax.fori_loop`` over ``block_step`` on arrays): the kernel's
    specification."""
    seed = jnp.arange(prog.n_seeds, dtype=jnp.int32)

    def launch(st: FusedState, hp, envp, logs):
        hp = tuple(hp[i] for i in range(4))
        p = env_dict(prog.env.fields, envp)

        def body(i, c):
            w, b, logs = c
            box = [w, list(logs)]

            def add(idx, v, m):
                idx = idx if m is None else jnp.where(m, idx, box[0].shape[0])
                box[0] = box[0].at[idx].add(v, mode="drop")

            def put(j, idx, v, m):
                box[1][j] = box[1][j].at[jnp.where(m, idx, box[1][j].shape[0])].set(v, mode="drop")

            mem = Memory(gather=lambda idx, m: jnp.where(m, box[0][idx], 0.0), add=add, put=put)
            b = block_step(prog, seed, b, st.counter + i.astype(jnp.uint32), mem, hp, p)
            return box[0], b, tuple(box[1])

        w, b, logs = jax.lax.fori_loop(0, prog.steps, body, (st.weights.reshape(-1), st.lanes, tuple(logs)))
        return FusedState(w.reshape(st.weights.shape), b, st.counter + jnp.uint32(prog.steps)), logs

    return launch


def make_launch(prog: Program, impl: str, fallback: bool = False):
    """``impl``: "kernel" (Pallas on a GPU), "interpret" (the kernel in Pallas' interpreter) or
    "reference" (plain JAX). The kernel is ``guard_batch``'ed (``fallback``: see there)."""
    if impl == "reference":
        return launch_reference(prog)
    if impl in ("kernel", "interpret"):
        return guard_batch(prog, launch_kernel(prog, impl == "interpret"), fallback)
    raise ValueError(f"impl must be kernel, interpret or reference, got {impl!r}")


MAX_FLAT = 2**31  # the kernel's table offsets are int32


def guard_batch(prog: Program, launch, fallback: bool):
    """``launch`` with a check of the batch it is vmapped over (the engine's learners, one launch):
    the kernel addresses every learner's table through int32 offsets, so the learners' tables
    together must hold fewer than ``MAX_FLAT`` weights (``coverage.table_reason`` checks one
    learner; the batch is only known here, when the vmap is traced). Past it: a ValueError naming
    the sizes (``backend: fused``), or with ``fallback`` (``backend: auto``) the plain-JAX reference
    program vmapped instead (the same step and random numbers; XLA indexes each learner's table
    apart). A vmap nested around this one multiplies the batch unchecked."""
    per = prog.n_seeds * prog.n_features * prog.n_actions

    @jax.custom_batching.custom_vmap
    def guarded(st, hp, envp, logs):
        return launch(st, hp, envp, logs)

    @guarded.def_vmap
    def rule(axis_size, in_batched, st, hp, envp, logs):
        impl = launch
        if axis_size * per >= MAX_FLAT:
            msg = (
                f"{axis_size} learners x {per} weights = {axis_size * per} table weights in one fused launch "
                f"pass the kernel's int32 offsets (< {MAX_FLAT}): run fewer seeds per process or backend: xla"
            )
            if not fallback:
                raise ValueError(f"static.backend: fused: {msg}")
            warnings.warn(f"backend auto: {msg}; running the fused step's plain-JAX program instead", stacklevel=2)
            impl = launch_reference(prog)
        in_axes = tuple(jax.tree_util.tree_map(lambda b: 0 if b else None, ib) for ib in in_batched)
        out = jax.vmap(impl, in_axes=in_axes)(st, hp, envp, logs)
        return out, jax.tree_util.tree_map(lambda _: True, out)

    return guarded
