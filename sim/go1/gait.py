"""Trot gait: phase schedule, stance sweep, swing trajectories and Raibert foot placement.

All foot positions are foot-sphere centres relative to each hip joint, in the trunk frame [m].
The gait is purely kinematic planning; sim/go1/walker.py turns the targets into torques.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from trailblaze.sim.go1.description import GO1, RobotDescription

# Leg phase offsets (FR, FL, RR, RL): diagonal pairs FR+RL and FL+RR alternate.
TROT_OFFSETS: np.ndarray = np.array([0.0, 0.5, 0.5, 0.0])


@dataclass(frozen=True)
class GaitParams:
    """Trot parameters.

    period_s: full gait cycle [s]; duty: stance fraction of the cycle; swing_height_m: foot
    clearance at mid-swing [m]; leg_height_m: hip-to-foot-centre vertical distance in stance
    [m] (trunk height = leg_height_m + foot radius on flat ground); raibert_gain_s: velocity-
    error feedback on the touchdown point [s] (0.12, below the capture-point value
    sqrt(h/g) ~ 0.17 s: 0.08 was too weak to catch the lateral velocity error of a diagonal
    route's 90-degree corner); stance_width_m: extra lateral foot offset [m].
    """

    period_s: float = 0.34
    duty: float = 0.5
    swing_height_m: float = 0.07
    leg_height_m: float = 0.26
    raibert_gain_s: float = 0.12
    stance_width_m: float = 0.0


class TrotGait:
    """Foot-target generator for a trot that can stop (all feet down) at a phase boundary.

    Scalar per-leg code on purpose: for four legs plain floats are several times faster than
    small numpy arrays, and this runs once per control step.
    """

    def __init__(self, params: GaitParams, robot: RobotDescription = GO1) -> None:
        self.params = params
        self.nominal: list[tuple[float, float, float]] = [
            (0.0, math.copysign(abs(l1) + params.stance_width_m, l1), -params.leg_height_m)
            for l1 in robot.l1
        ]
        self.offsets: list[float] = [float(o) for o in TROT_OFFSETS]
        self.hips: list[tuple[float, float]] = [(float(h[0]), float(h[1])) for h in robot.hip_pos]
        self.reset()

    def reset(self) -> None:
        """Stand on the nominal footholds, gait stopped at phase 0."""
        self.phase = 0.0
        self.walking = False
        self.stop_requested = False
        self.pos: list[list[float]] = [list(n) for n in self.nominal]
        self.liftoff: list[list[float]] = [list(n) for n in self.nominal]
        self.stance: list[bool] = [True] * 4

    def leg_phases(self) -> list[float]:
        """Per-leg phase in [0, 1): stance while < duty."""
        return [(self.phase + o) % 1.0 for o in self.offsets]

    def start(self) -> None:
        """Start (or keep) trotting; cancels a pending stop."""
        self.walking = True
        self.stop_requested = False

    def request_stop(self) -> None:
        """Stop with all four feet down at the next swing touchdown."""
        if self.walking:
            self.stop_requested = True

    def step(
        self, dt: float, cmd: Sequence[float], v_meas_xy: Sequence[float]
    ) -> list[list[float]]:
        """Advance by dt [s]; return the four foot targets [x, y, z] at the end of the step.

        cmd: body velocity command (vx, vy [m/s], yaw rate [rad/s]), trunk frame.
        v_meas_xy: measured trunk velocity (vx, vy) [m/s], trunk frame (Raibert feedback).
        """
        p = self.params
        vx, vy, wz = float(cmd[0]), float(cmd[1]), float(cmd[2])
        if self.walking:
            self.phase = (self.phase + dt / p.period_s) % 1.0
        t_stance = p.duty * p.period_s
        ex = p.raibert_gain_s * (float(v_meas_xy[0]) - vx)
        ey = p.raibert_gain_s * (float(v_meas_xy[1]) - vy)
        touched = False
        for i in range(4):
            pos, nom = self.pos[i], self.nominal[i]
            hx, hy = self.hips[i]
            ph = (self.phase + self.offsets[i]) % 1.0
            in_stance = (ph < p.duty) or not self.walking
            if in_stance:
                if not self.stance[i]:
                    touched = True
                    self.stance[i] = True
                # Stance sweep: the foot moves opposite to the commanded body twist (the yaw
                # rate acts about the trunk origin, i.e. on hip offset + foot position).
                px, py = pos[0] + hx, pos[1] + hy
                pos[0] -= (vx - wz * py) * dt
                pos[1] -= (vy + wz * px) * dt
                pos[2] = nom[2]
                continue
            if self.stance[i]:
                self.stance[i] = False
                self.liftoff[i][:] = pos
            s = (ph - p.duty) / (1.0 - p.duty)
            td_x = nom[0] + 0.5 * t_stance * (vx - wz * (nom[1] + hy)) + ex
            td_y = nom[1] + 0.5 * t_stance * (vy + wz * (nom[0] + hx)) + ey
            blend = 0.5 - 0.5 * math.cos(math.pi * min(1.0, 1.2 * s))
            lo = self.liftoff[i]
            pos[0] = lo[0] + (td_x - lo[0]) * blend
            pos[1] = lo[1] + (td_y - lo[1]) * blend
            pos[2] = nom[2] + p.swing_height_m * 0.5 * (1.0 - math.cos(2.0 * math.pi * s))
        if touched and self.stop_requested:
            self.walking = False
            self.stop_requested = False
            self.stance = [True] * 4
            for i in range(4):
                self.pos[i][2] = self.nominal[i][2]
            # Snap the phase to the boundary so a restart begins with a clean swing.
            self.phase = round(self.phase * 2.0) / 2.0 % 1.0
        return [list(q) for q in self.pos]
