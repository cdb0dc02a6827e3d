"""The training regimes of Haslum 2019 §4.3 as BallTable static options plus traced params.

§4.3.2 trains one PPO policy per collaborator condition and DOF (2..6):

| regime | collaborator during training (P, D; v in rad/s) |
| --- | --- |
| ``none`` | none: the human holds still ("Balancing without Collaborator") |
| ``one`` | P = 1.0, D = 0.2, v = 1.0 |
| ``good`` | P ∈ [0.905, 1.135], D ∈ [0.15, 0.25], v ∈ [−1.5, 1.5] |
| ``all`` | P ∈ [0.1, 1.25], D ∈ [0.1, 1.1], v ∈ [−1.5, 1.5] (the test ranges) |
| ``bad`` | P ∈ [0.1, 0.33], D ∈ [0.15, 0.25], v ∈ [−1.5, 1.5] |

plus three at 5 DOF only: ``robot_robot`` (§4.3.3: one agent drives both manipulators,
10-D action, full observation) and two readings of §4.3.4 (the human's sensors too,
``obs="full"``): ``more_info_text`` as its text defines it (P = 1.0, D = 0.2, v = 1.0, the
``one`` partner) and ``more_info`` as the captions of Figs. 5.17 and 5.18 state it (the
``good`` ranges). The thesis does not say which one it ran; both are trained and reported.

Choices where the thesis is silent, all documented here and tested:
- ``none`` runs as the PD env with P = D = 0: the PD target is then 0 every step and the
  human grip never leaves its rest pose, the same physics as ``collaborator="static"``
  (``tests/studies/test_hrc.py`` checks equality step by step). That lets ``none`` share one jit
  with ``one``/``good``/``all``/``bad`` of its DOF, since P, D, v are traced.
- ``none`` and ``robot_robot`` train at v = 1.0 (no range is given; 1.0 is the test speed).
"""

from __future__ import annotations

from dataclasses import dataclass

from jaxrl_hrc.core.schema import ConfigError

DOFS = (2, 3, 4, 5, 6)
# traced collaborator ranges, (lo, hi) per quantity (§4.3.2)
RANGES = {
    "none": {"P": (0.0, 0.0), "D": (0.0, 0.0), "v": (1.0, 1.0)},
    "one": {"P": (1.0, 1.0), "D": (0.2, 0.2), "v": (1.0, 1.0)},
    "good": {"P": (0.905, 1.135), "D": (0.15, 0.25), "v": (-1.5, 1.5)},
    "all": {"P": (0.1, 1.25), "D": (0.1, 1.1), "v": (-1.5, 1.5)},
    "bad": {"P": (0.1, 0.33), "D": (0.15, 0.25), "v": (-1.5, 1.5)},
}
PD_REGIMES = ("none", "one", "good", "all", "bad")  # run at every DOF of the config
FIXED_DOF = {"robot_robot": 5, "more_info_text": 5, "more_info": 5}  # §4.3.3, §4.3.4
REGIMES = PD_REGIMES + tuple(FIXED_DOF)
_RANGE_OF = {"robot_robot": "none", "more_info_text": "one", "more_info": "good"}


@dataclass(frozen=True)
class Regime:
    """One training condition at one DOF: env static options and traced param ranges."""

    name: str
    dof: int
    mode: str  # BallTable mode
    obs: str  # BallTable obs
    ranges: dict  # {"P": (lo, hi), "D": ..., "v": ...}
    with_collaborator: bool  # a PD human trains alongside (False: none, robot_robot)

    @property
    def trains_v_range(self) -> bool:
        """Trained over a range of goal speeds (§4.3.1: v in [-1.5, 1.5]), not one speed."""
        lo, hi = self.ranges["v"]
        return lo != hi

    @property
    def env_static(self) -> dict:
        return {"dof": self.dof, "collaborator": "pd", "obs": self.obs, "mode": self.mode}

    @property
    def env_params(self) -> dict:
        """BallTableParams overrides: P_lo, P_hi, D_lo, D_hi, v_lo, v_hi."""
        return {f"{k}_{end}": float(v) for k, (lo, hi) in self.ranges.items() for end, v in (("lo", lo), ("hi", hi))}

    @property
    def group(self) -> str:
        """Name of the static config (one jit) this regime trains in."""
        if self.mode == "robot_robot":
            return f"robot_robot_dof{self.dof}"
        return f"dof{self.dof}" if self.obs == "own" else f"full_obs_dof{self.dof}"


def regime(name: str, dof: int | None = None) -> Regime:
    """The ``Regime`` ``name`` at ``dof`` (ignored for robot_robot and the more_info pair: 5 DOF)."""
    if name not in REGIMES:
        raise ConfigError(f"regimes: unknown regime {name!r}; allowed: {', '.join(REGIMES)}")
    dof = FIXED_DOF.get(name, dof)
    if dof not in DOFS:
        raise ConfigError(f"dofs: expected one of {', '.join(map(str, DOFS))}, got {dof!r}")
    ranges = RANGES[_RANGE_OF.get(name, name)]
    mode = "robot_robot" if name == "robot_robot" else "single"
    obs = "own" if name in PD_REGIMES else "full"
    with_collab = name not in ("none", "robot_robot")
    return Regime(name, dof, mode, obs, dict(ranges), with_collab)


def suite_regimes(names, dofs) -> list[Regime]:
    """Every (regime, DOF) of a suite: PD regimes × ``dofs`` (in the order given), fixed-DOF
    ones once each. Within a DOF the regimes follow ``REGIMES``, whatever order ``names`` has,
    so a group's sweep (and its batch order) is the same in every config that runs it."""
    names = [n for n in REGIMES if n in names]
    out = []
    for dof in dofs:
        out += [regime(n, dof) for n in names if n in PD_REGIMES]
    out += [regime(n) for n in names if n in FIXED_DOF]
    return out


def by_group(regimes) -> dict[str, list[Regime]]:
    """Regimes keyed by their static-config group, in first-seen order."""
    groups: dict[str, list[Regime]] = {}
    for r in regimes:
        groups.setdefault(r.group, []).append(r)
    return groups
