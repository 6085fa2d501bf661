"""The paper's eight reward formulations, Eqs. (basic_reward) to (potential_field).

Each reward is the base structure of Eq. (basic_reward) with one step term r_step:

========  =============  ==========================================================
name      unsafe gate    r_step
========  =============  ==========================================================
sge / fe  yes / no       0
sgd / fd  yes / no       n_d
sgpe/fpe  yes / no       n_d if n_d > 0 else r0
sga / fa  yes / no       n_d if n_d > 0; else the potential-field change if both the
                         previous and the current map have more than one frontier;
                         else r0
========  =============  ==========================================================

"Safety-gated" rewards pay r_unsafe whenever the filter intervened (a_pi != a_sigma); the
free variants drop that case, so r_exp is paid on reaching rho* whatever the filter did.

The sign of the potential-field term. Eq. (reward4) writes Phi_{t-1} - Phi_t, but Phi
(Eq. potential_field) grows as the agent nears a high-gain frontier, so that literal reading
pays the agent for walking *away* from frontiers, against the text ("promote movement
towards high-gain frontiers"). We use the reading that matches the text, Phi_t - Phi_{t-1};
``RewardConfig(literal_potential=True)`` restores the printed sign.
"""

from __future__ import annotations

from dataclasses import dataclass

REWARDS = ("sge", "sgd", "sgpe", "sga", "fe", "fd", "fpe", "fa")
TIME_REWARD = "time"
"""Not the paper's: -1 for every step that ends below rho*, 0 for the one that reaches it, so
an episode's undiscounted return is minus the steps to the coverage target (what
``trailblaze eval`` measures); no safety gate, no r_exp, no shaping."""


@dataclass(frozen=True)
class RewardConfig:
    """Constants of Table "Parameters" and the formulation to use."""

    name: str = "sga"
    """One of ``REWARDS``."""
    r_unsafe: float = -1.0
    """Penalty when the safety filter intervenes (safety-gated variants only)."""
    r0: float = -0.5
    """Step penalty for no progress."""
    r_exp: float = 100.0
    """Reward on reaching the coverage threshold rho*."""
    literal_potential: bool = False
    """Use the printed Phi_{t-1} - Phi_t instead of Phi_t - Phi_{t-1} (module docstring)."""

    def __post_init__(self) -> None:
        if self.name not in (*REWARDS, TIME_REWARD):
            raise ValueError(f"reward must be one of {', '.join(REWARDS)}, {TIME_REWARD}; "
                             f"got {self.name!r}")

    @property
    def safety_gated(self) -> bool:
        return self.name.startswith("sg")

    @property
    def kind(self) -> str:
        """The step-term family: 'e', 'd', 'pe' or 'a'."""
        return self.name[2:] if self.safety_gated else self.name[1:]


@dataclass(frozen=True)
class StepOutcome:
    """What one step did, as the reward sees it."""

    intervened: bool
    """a_pi != a_sigma."""
    coverage: float
    """rho after the step."""
    target_coverage: float
    """rho*."""
    n_discovered: int
    """n_d: cells that became known in this step."""
    potential_prev: float
    """Phi_{t-1}."""
    potential: float
    """Phi_t."""
    frontiers_prev: int
    """|V^f_{t-1}|."""
    frontiers: int
    """|V^f_t|."""


def step_term(cfg: RewardConfig, o: StepOutcome) -> float:
    """r_step of the formulation ``cfg.kind``."""
    kind = cfg.kind
    if kind == "e":
        return 0.0
    if kind == "d":
        return float(o.n_discovered)
    if o.n_discovered > 0:
        return float(o.n_discovered)
    if kind == "a" and o.frontiers_prev > 1 and o.frontiers > 1:
        delta = o.potential - o.potential_prev
        return -delta if cfg.literal_potential else delta
    return cfg.r0


def reward_terms(cfg: RewardConfig, o: StepOutcome) -> dict[str, float]:
    """The reward split into its terms: at most one is non-zero; they sum to the reward."""
    terms = {"reward_unsafe": 0.0, "reward_exp": 0.0, "reward_step": 0.0}
    if cfg.name == TIME_REWARD:
        terms["reward_step"] = 0.0 if o.coverage >= o.target_coverage else -1.0
    elif cfg.safety_gated and o.intervened:
        terms["reward_unsafe"] = cfg.r_unsafe
    elif o.coverage >= o.target_coverage:
        terms["reward_exp"] = cfg.r_exp
    else:
        terms["reward_step"] = step_term(cfg, o)
    return terms


def reward(cfg: RewardConfig, o: StepOutcome) -> float:
    """r_t of Eq. (basic_reward)."""
    return sum(reward_terms(cfg, o).values())
