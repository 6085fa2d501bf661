"""Trot gait: phase schedule, stance sweep, swing trajectories and Raibert foot placement.

All foot positions are foot-sphere centres relative to each hip joint, in the trunk frame [m].
The gait is purely kinematic planning; sim/locomotion.py turns the targets into torques.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim import go1_constants as C
from sim.leg_ik import LEG_SIDE

# Leg phase offsets (FR, FL, RR, RL): diagonal pairs FR+RL and FL+RR alternate.
TROT_OFFSETS: np.ndarray = np.array([0.0, 0.5, 0.5, 0.0])


@dataclass(frozen=True)
class GaitParams:
    """Trot parameters.

    period_s: full gait cycle [s]; duty: stance fraction of the cycle; swing_height_m: foot
    clearance at mid-swing [m]; leg_height_m: hip-to-foot-centre vertical distance in stance
    [m] (trunk height = leg_height_m + foot radius on flat ground); raibert_gain_s: velocity-
    error feedback on the touchdown point [s]; stance_width_m: extra lateral foot offset [m].
    """

    period_s: float = 0.34
    duty: float = 0.5
    swing_height_m: float = 0.07
    leg_height_m: float = 0.26
    raibert_gain_s: float = 0.08
    stance_width_m: float = 0.0


class TrotGait:
    """Foot-target generator for a trot that can stop (all feet down) at a phase boundary."""

    def __init__(self, params: GaitParams) -> None:
        self.params = params
        lateral = LEG_SIDE * (C.THIGH_OFFSET_Y + params.stance_width_m)
        self.nominal = np.column_stack([np.zeros(4), lateral, np.full(4, -params.leg_height_m)])
        self.reset()

    def reset(self) -> None:
        """Stand on the nominal footholds, gait stopped at phase 0."""
        self.phase = 0.0
        self.walking = False
        self.stop_requested = False
        self.pos = self.nominal.copy()
        self.liftoff = self.nominal.copy()
        self.stance = np.ones(4, dtype=bool)

    def leg_phases(self) -> np.ndarray:
        """Per-leg phase in [0, 1): stance while < duty."""
        return (self.phase + TROT_OFFSETS) % 1.0

    def start(self) -> None:
        """Start (or keep) trotting; cancels a pending stop."""
        self.walking = True
        self.stop_requested = False

    def request_stop(self) -> None:
        """Stop with all four feet down at the next swing touchdown."""
        if self.walking:
            self.stop_requested = True

    def step(self, dt: float, cmd: np.ndarray, v_meas_xy: np.ndarray) -> np.ndarray:
        """Advance by dt [s]; return the (4, 3) foot targets at the end of the step.

        cmd: body velocity command (vx, vy [m/s], yaw rate [rad/s]), trunk frame.
        v_meas_xy: measured trunk velocity (vx, vy) [m/s], trunk frame (Raibert feedback).
        """
        p = self.params
        vx, vy, wz = float(cmd[0]), float(cmd[1]), float(cmd[2])
        pos = self.pos
        # Stance sweep: feet move opposite to the commanded body twist (rigid-ground contact).
        st = self.stance
        if st.any():
            dx = -(vx - wz * pos[st, 1]) * dt
            dy = -(vy + wz * pos[st, 0]) * dt
            pos[st, 0] += dx
            pos[st, 1] += dy
            pos[st, 2] = self.nominal[st, 2]
        if not self.walking:
            return pos.copy()

        old_phases = self.leg_phases()
        self.phase = (self.phase + dt / p.period_s) % 1.0
        phases = self.leg_phases()
        stance_now = phases < p.duty
        lifted = self.stance & ~stance_now
        self.liftoff[lifted] = pos[lifted]
        touched = ~self.stance & stance_now
        # Touchdown wrap detection also covers a phase that jumped across the boundary.
        touched |= ~self.stance & (phases < old_phases)
        self.stance = stance_now

        swing = ~stance_now
        if swing.any():
            t_stance = p.duty * p.period_s
            s = (phases[swing] - p.duty) / (1.0 - p.duty)
            nom = self.nominal[swing]
            td_x = nom[:, 0] + 0.5 * t_stance * (vx - wz * nom[:, 1])
            td_y = nom[:, 1] + 0.5 * t_stance * (vy + wz * nom[:, 0])
            td_x += p.raibert_gain_s * (float(v_meas_xy[0]) - vx)
            td_y += p.raibert_gain_s * (float(v_meas_xy[1]) - vy)
            blend = 0.5 - 0.5 * np.cos(math.pi * np.minimum(1.0, 1.2 * s))
            lo = self.liftoff[swing]
            pos[swing, 0] = lo[:, 0] + (td_x - lo[:, 0]) * blend
            pos[swing, 1] = lo[:, 1] + (td_y - lo[:, 1]) * blend
            pos[swing, 2] = nom[:, 2] + p.swing_height_m * 0.5 * (1.0 - np.cos(2 * math.pi * s))
        if touched.any():
            pos[touched, 2] = self.nominal[touched, 2]
            if self.stop_requested:
                self.walking = False
                self.stop_requested = False
                self.stance[:] = True
                # Snap the phase to the boundary so a restart begins with a clean swing.
                self.phase = round(self.phase * 2.0) / 2.0 % 1.0
        return pos.copy()
