"""Coulom swimmer physics: checks against an independent NumPy Newton–Euler solver,
conservation/symmetry laws, analytic cases and the float64 path."""

import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from envs_mjx import swimmer
from envs_mjx.swimmer import Swimmer, SwimmerParams, dynamics

P = SwimmerParams()


def np_dynamics(x, u, m=1.0, l=1.0, k=10.0):
    """Reference ẋ: solve the full Newton–Euler system in the head-based coordinates.

    Unknowns: head acceleration Ä_0 (2), midpoint accelerations G̈_i (2n), θ̈_i (n) and the
    joint forces f_1 .. f_{n-1} (2(n-1)); f_i acts on segment i at A_i, −f_i on segment i+1.
    Equations: kinematics of G̈_i (2n), Newton (2n), Euler about G_i (n).
    """
    x = np.asarray(x, np.float64)
    u = np.asarray(u, np.float64)
    n = (len(x) - 2) // 2
    vg, th, om = x[:2], x[2::2], x[3::2]
    p = np.stack([np.cos(th), np.sin(th)], 1)
    nr = np.stack([-np.sin(th), np.cos(th)], 1)
    # midpoint velocity relative to the head: Σ_{j<i} l θ̇_j n_j + (l/2) θ̇_i n_i
    rel = np.array([sum(l * om[j] * nr[j] for j in range(i)) + 0.5 * l * om[i] * nr[i] for i in range(n)])
    vmid = vg - rel.mean(0) + rel  # head velocity chosen so that mean(vmid) = Ġ
    F = np.array([-k * l * (vmid[i] @ nr[i]) * nr[i] for i in range(n)])
    M = -k * om * l**3 / 12
    J = m * l * l / 12
    tau = np.array([(u[i - 1] if i > 0 else 0.0) - (u[i] if i < n - 1 else 0.0) for i in range(n)])
    N = 5 * n
    iA, iG, iT, iF = 0, 2, 2 + 2 * n, 2 + 3 * n
    A, b = np.zeros((N, N)), np.zeros(N)
    row = 0
    for i in range(n):  # G̈_i − Ä_0 − Σ_{j<i} l θ̈_j n_j − (l/2) θ̈_i n_i = centripetal terms
        for d in range(2):
            A[row, iG + 2 * i + d] = 1
            A[row, iA + d] = -1
            cent = 0.0
            for j in range(i + 1):
                w = l if j < i else 0.5 * l
                A[row, iT + j] = -w * nr[j, d]
                cent -= w * om[j] ** 2 * p[j, d]
            b[row] = cent
            row += 1
    for i in range(n):  # m G̈_i − f_i + f_{i−1} = F_i
        for d in range(2):
            A[row, iG + 2 * i + d] = m
            if i < n - 1:
                A[row, iF + 2 * i + d] = -1
            if i > 0:
                A[row, iF + 2 * (i - 1) + d] = 1
            b[row] = F[i, d]
            row += 1
    for i in range(n):  # J θ̈_i − (l/2) p_i × (f_i + f_{i−1}) = M_i + τ_i
        A[row, iT + i] = J
        for jf in (i, i - 1):
            if 0 <= jf < n - 1:
                A[row, iF + 2 * jf] -= 0.5 * l * -p[i, 1]
                A[row, iF + 2 * jf + 1] -= 0.5 * l * p[i, 0]
        b[row] = M[i] + tau[i]
        row += 1
    z = np.linalg.solve(A, b)
    gdd = z[iG : iG + 2 * n].reshape(n, 2).mean(0)
    out = np.empty_like(x)
    out[:2], out[2::2], out[3::2] = gdd, om, z[iT : iT + n]
    return out, vmid, F, M


def random_states(rng, n, count, vel=2.0):
    x = np.zeros((count, 2 * n + 2))
    x[:, :2] = rng.uniform(-vel, vel, (count, 2))
    x[:, 2::2] = rng.uniform(-np.pi, np.pi, (count, n))
    x[:, 3::2] = rng.uniform(-3 * vel, 3 * vel, (count, n))
    return x


def kinetic_energy(x, m=1.0, l=1.0):
    n = (x.shape[-1] - 2) // 2
    _, cu = swimmer._unit_matrices(n)
    th, om = x[2::2], x[3::2]
    normal = jnp.stack([-jnp.sin(th), jnp.cos(th)], -1)
    vmid = x[:2] + (jnp.asarray(cu, x.dtype) * l * om) @ normal
    return 0.5 * m * jnp.sum(vmid**2) + 0.5 * (m * l * l / 12) * jnp.sum(om**2)


dyn = jax.jit(dynamics, static_argnames="solver")
dyn_batch = jax.jit(jax.vmap(dynamics, (0, 0, None)))
dyn_batch_gauss = jax.jit(jax.vmap(lambda x, u, p: dynamics(x, u, p, "gauss"), (0, 0, None)))
dyn_batch_unrolled = jax.jit(jax.vmap(lambda x, u, p: dynamics(x, u, p, "unrolled"), (0, 0, None)))


@pytest.mark.parametrize("n", [2, 3, pytest.param(6, marks=pytest.mark.slow)])
def test_matches_numpy_newton_euler(n):
    rng = np.random.default_rng(n)
    x = random_states(rng, n, 32)
    u = rng.uniform(-5, 5, (32, n - 1))
    ref = np.stack([np_dynamics(xi, ui)[0] for xi, ui in zip(x, u)])
    got = np.asarray(dyn_batch(jnp.asarray(x, jnp.float32), jnp.asarray(u, jnp.float32), P))
    np.testing.assert_allclose(got, ref, rtol=2e-3, atol=2e-3 * np.abs(ref).max())
    gauss = np.asarray(dyn_batch_gauss(jnp.asarray(x, jnp.float32), jnp.asarray(u, jnp.float32), P))
    np.testing.assert_allclose(gauss, got, rtol=1e-3, atol=1e-3 * np.abs(ref).max())
    unrolled = np.asarray(dyn_batch_unrolled(jnp.asarray(x, jnp.float32), jnp.asarray(u, jnp.float32), P))
    np.testing.assert_allclose(unrolled, ref, rtol=2e-3, atol=2e-3 * np.abs(ref).max())
    # other physical constants (traced params) also agree
    q = SwimmerParams(mass=2.0, length=0.7, viscosity=3.0)
    ref_q = np.stack([np_dynamics(xi, ui, 2.0, 0.7, 3.0)[0] for xi, ui in zip(x[:4], u[:4])])
    got_q = np.asarray(dyn_batch(jnp.asarray(x[:4], jnp.float32), jnp.asarray(u[:4], jnp.float32), q))
    np.testing.assert_allclose(got_q, ref_q, rtol=2e-3, atol=2e-3 * np.abs(ref_q).max())


def test_at_rest_nothing_moves():
    for n in (3, 6):
        x = jnp.zeros((2, 2 * n + 2)).at[:, 2::2].set(jnp.linspace(-1, 1, n))
        assert np.all(np.asarray(dyn_batch(x, jnp.zeros((2, n - 1)), P)) == 0)
        assert np.all(np.asarray(dyn_batch_gauss(x, jnp.zeros((2, n - 1)), P)) == 0)
        assert np.all(np.asarray(dyn_batch_unrolled(x, jnp.zeros((2, n - 1)), P)) == 0)


def test_straight_swimmer_along_axis_feels_no_drag():
    n, th0, v = 4, 0.3, 1.7
    x = jnp.zeros(2 * n + 2).at[2::2].set(th0).at[:2].set(v * jnp.array([np.cos(th0), np.sin(th0)]))
    xd = np.asarray(dyn(x, jnp.zeros(n - 1), P))
    np.testing.assert_allclose(xd, 0.0, atol=1e-5)


def test_straight_swimmer_sideways_analytic():
    # every segment feels −k l v n and decelerates alone: G̈ = −(k/m) v n, θ̈ = 0, f = 0
    n, th0, v = 3, -0.4, 0.9
    nrm = np.array([-np.sin(th0), np.cos(th0)])
    x = jnp.zeros(2 * n + 2).at[2::2].set(th0).at[:2].set(v * nrm)
    xd = np.asarray(dyn(x, jnp.zeros(n - 1), P))
    np.testing.assert_allclose(xd[:2], -P.viscosity / P.mass * v * nrm, rtol=1e-5)
    np.testing.assert_allclose(xd[2:], 0.0, atol=1e-5)


def test_single_joint_torque_hand_computed():
    # 2 links straight at rest, torque u, no drag yet. The swimmer folds into a "V": by
    # symmetry θ̈_1 = −θ̈_2 and both midpoints move alike, so momentum conservation keeps
    # them unaccelerated (the joint moves instead); no internal force, hence J θ̈_2 = u.
    u = 1.5
    xd = np.asarray(dyn(jnp.zeros(6), jnp.array([u]), P))
    expected = u / (P.mass * P.length**2 / 12)
    np.testing.assert_allclose(xd[[0, 1, 2, 4]], 0.0, atol=1e-6)
    np.testing.assert_allclose(xd[[3, 5]], [-expected, expected], rtol=1e-5)


def test_kinetic_energy_never_increases_without_torque():
    rng = np.random.default_rng(0)
    for n in (3, 6):
        x = jnp.asarray(random_states(rng, n, 256), jnp.float32)
        xd = dyn_batch(x, jnp.zeros((256, n - 1)), P)
        rate = jax.vmap(lambda a, b: jax.jvp(kinetic_energy, (a,), (b,))[1])(x, xd)
        # the rate equals the water's power Σ F·Ġ + Σ M θ̇ (internal forces do no net work)
        power = []
        for xi in np.asarray(x, np.float64):
            _, vmid, F, M = np_dynamics(xi, np.zeros(n - 1))
            power.append(np.sum(F * vmid) + np.sum(M * xi[3::2]))
        power = np.array(power)
        assert np.all(power <= 0)
        np.testing.assert_allclose(rate, power, rtol=1e-3, atol=1e-3 * np.abs(power).max())
        assert np.all(np.asarray(rate) <= 1e-4 * np.abs(power).max())


@pytest.mark.slow
def test_kinetic_energy_decreases_along_trajectory():
    env = Swimmer(6, obs="full")
    rng = np.random.default_rng(1)
    x0 = jnp.asarray(random_states(rng, 6, 8), jnp.float32)
    state = jax.vmap(lambda x: swimmer.SwimmerState(jnp.zeros(2), x, jnp.zeros((), jnp.int32)))(x0)

    def roll(s, _):
        s = jax.vmap(lambda s: env.step(jax.random.PRNGKey(0), s, jnp.zeros(5), P)[1])(s)
        return s, jax.vmap(kinetic_energy)(s.x)

    _, ke = jax.jit(lambda s: jax.lax.scan(roll, s, None, 100))(state)
    ke = np.concatenate([jax.vmap(kinetic_energy)(x0)[None], np.asarray(ke)])
    assert np.all(np.diff(ke, axis=0) <= 1e-6 * ke[0])
    assert np.all(ke[-1] < 0.05 * ke[0])


def test_mirror_and_rotation_symmetry():
    rng = np.random.default_rng(2)
    n = 5
    x = jnp.asarray(random_states(rng, n, 64), jnp.float32)
    u = jnp.asarray(rng.uniform(-5, 5, (64, n - 1)), jnp.float32)
    xd = np.asarray(dyn_batch(x, u, P))
    # mirror in the x axis: θ → −θ, Ẏ → −Ẏ, u → −u
    flip = np.ones(2 * n + 2)
    flip[1:] = -1
    xd_m = np.asarray(dyn_batch(x * flip, -u, P))
    np.testing.assert_allclose(xd_m, xd * flip, rtol=1e-4, atol=1e-3)
    # rotate the whole swimmer by α: G's velocity and acceleration rotate, θ̈ unchanged
    a = 0.7
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    xr = np.asarray(x).copy()
    xr[:, :2] = xr[:, :2] @ rot.T
    xr[:, 2::2] += a
    xd_r = np.asarray(dyn_batch(jnp.asarray(xr, jnp.float32), u, P))
    np.testing.assert_allclose(xd_r[:, :2], xd[:, :2] @ rot.T, rtol=1e-3, atol=1e-3)
    np.testing.assert_allclose(xd_r[:, 2:], xd[:, 2:], rtol=1e-3, atol=1e-3)


def test_momentum_consistency():
    # total momentum n m Ġ changes only by the water's forces: n m G̈ = Σ F_i, with the
    # midpoint velocities Ġ_i differentiated from G_i = A_0 + Σ_j B_ij p_j (head-based)
    rng = np.random.default_rng(3)
    n = 4
    x = random_states(rng, n, 16)
    u = rng.uniform(-5, 5, (16, n - 1))
    xd = np.asarray(dyn_batch(jnp.asarray(x, jnp.float32), jnp.asarray(u, jnp.float32), P))
    for xi, xdi in zip(x, xd):
        _, vmid, F, _ = np_dynamics(xi, np.zeros(n - 1))
        np.testing.assert_allclose(vmid.mean(0), xi[:2], atol=1e-12)
        np.testing.assert_allclose(n * P.mass * xdi[:2], F.sum(0), rtol=1e-3, atol=1e-3)
    # along a simulated trajectory, G's recorded position equals the midpoints' mean,
    # where the midpoints are integrated independently from head-based kinematics
    env = Swimmer(n, obs="full", n_substeps=8)
    _, state = env.reset(jax.random.PRNGKey(4), P)
    state = state.replace(x=jnp.asarray(x[0], jnp.float32))
    h = P.dt / 8
    p = np.stack([np.cos(x[0, 2::2]), np.sin(x[0, 2::2])], 1)
    mids = np.array([p[:i].sum(0) + 0.5 * p[i] for i in range(n)])
    mids -= mids.mean(0)  # G starts at the origin
    step = jax.jit(env.step)
    for t in range(10):
        xs = np.asarray(state.x, np.float64)
        for _ in range(8):
            _, vmid, _, _ = np_dynamics(xs, np.zeros(n - 1))
            mids = mids + h * vmid
            xs = xs + h * np_dynamics(xs, np.zeros(n - 1))[0]
        _, state, *_ = step(None, state, jnp.zeros(n - 1), P)
    np.testing.assert_allclose(mids.mean(0), np.asarray(state.pos), atol=1e-4)
    assert np.linalg.norm(np.asarray(state.pos)) > 1e-2  # G did move


FLOAT64_SCRIPT = """
import jax, jax.numpy as jnp, numpy as np
jax.config.update("jax_enable_x64", True)
import envs_mjx
from envs_mjx.swimmer import dynamics, SwimmerParams
from tests.envs.test_swimmer_physics import np_dynamics, random_states, kinetic_energy
rng = np.random.default_rng(5)
x = random_states(rng, 6, 16); u = rng.uniform(-5, 5, (16, 5))
for solver in ("lu", "gauss"):
    got = jax.jit(jax.vmap(lambda a, b: dynamics(a, b, SwimmerParams(), solver)))(jnp.asarray(x), jnp.asarray(u))
    assert got.dtype == jnp.float64
    ref = np.stack([np_dynamics(a, b)[0] for a, b in zip(x, u)])
    np.testing.assert_allclose(np.asarray(got), ref, rtol=1e-10, atol=1e-10)
xd = jax.jit(jax.vmap(dynamics, (0, 0, None)))(jnp.asarray(x), jnp.zeros((16, 5)), SwimmerParams())
rate = jax.vmap(lambda a, b: jax.jvp(kinetic_energy, (a,), (b,))[1])(jnp.asarray(x), xd)
assert np.all(np.asarray(rate) <= 1e-12), rate
env, p = envs_mjx.make("Swimmer6")
obs, s = env.reset(jax.random.PRNGKey(0), p)
obs, s, r, *_ = jax.jit(env.step)(None, s, jnp.ones(5), p)
assert obs.dtype == jnp.float64 and r.dtype == jnp.float64 and s.pos.dtype == jnp.float64
print("ok")
"""


@pytest.mark.slow
def test_float64_path():
    out = subprocess.run(
        [sys.executable, "-c", FLOAT64_SCRIPT],
        capture_output=True,
        text=True,
        cwd=str(__import__("pathlib").Path(__file__).resolve().parents[2]),
    )
    assert out.returncode == 0 and "ok" in out.stdout, out.stderr[-3000:]
