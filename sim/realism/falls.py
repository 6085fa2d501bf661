"""What preceded a fall: the trunk's attitude, the feet, the last collision and push."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np

from trailblaze.sim.go1 import constants as C

WINDOW_S = 1.0
"""How far back before a fall the watch looks, seconds of sim time."""
SLIP_M_S = 0.5
"""A foot touching the ground and moving horizontally faster than this slips, m/s (walking
the quick arena, seeds 0 and 1, a touching foot moved at most 0.22 m/s between two control
steps: docs/RESULTS.md, "Falls explained")."""
SLIP_ONSET_M_S = 0.3
"""A slip (a foot faster than ``SLIP_M_S``) began when a touching foot first moved faster
than this, m/s (the slip's time when it is compared with the other triggers)."""
TILT_RATE_RAD_S = 0.3
"""A trunk tilt rising faster than this over the window (least-squares slope) is a tilt
trend, rad/s."""
UNSTABLE_TILT_RAD = 0.25
"""A trunk already this far off level (roll / pitch) before the fall's last ``FALL_TAIL_S``,
with the feet gripping, means the controller had lost the attitude: cause ``unstable`` (the
actuation-lag falls: pitch swinging +-0.2-0.3 rad and roll past 0.25 rad over ~0.6 s before
a foot slid; a slip fall on ice stays within 0.17 rad until its last 0.3 s)."""
FALL_TAIL_S = 0.3
"""The last part of the window, seconds: the fall itself (every fall tilts there)."""
TRIP_NORMAL_Z = 0.7
"""A foot contact whose normal is steeper than this (|n_z| below it: more than ~45 degrees
from vertical) is the foot striking an edge or a face of the terrain or an obstacle: a trip.
Flat ground and gentle slopes give |n_z| ~ 1."""
CAUSES = ("collision", "push", "unstable", "trip", "slip", "tilt", "unknown")
"""``summary["fall"]["cause"]``: the first trigger within the window, else the tilt trend.
unstable: the controller lost the attitude (``UNSTABLE_TILT_RAD``); trip: a foot struck an
edge (``TRIP_NORMAL_Z``); slip: a foot touching the ground slid."""


class FallWatch:
    """A ring buffer, one row per control step, of the trunk's roll and pitch and the feet's
    positions over the last ``WINDOW_S``; ``explain`` reads it when the robot falls."""

    def __init__(self, model: mujoco.MjModel, prefix: str, control_dt_s: float) -> None:
        self.trunk = model.body(prefix + C.TRUNK_BODY).id
        self.feet = np.array([model.geom(prefix + n).id for n in C.FOOT_GEOMS])
        self.names = C.FOOT_GEOMS
        n = max(3, round(WINDOW_S / control_dt_s) + 1)
        self.t = np.full(n, np.nan)
        self.zaxis = np.zeros((n, 3))  # the trunk's z axis in the world (xmat row 3)
        self.foot = np.zeros((n, len(self.feet), 3))
        self.touch = np.zeros((n, len(self.feet)), dtype=bool)
        self.edge = np.zeros((n, len(self.feet)), dtype=bool)  # an edge strike (trip)
        self.k = 0
        slot = np.full(model.ngeom, len(self.feet), dtype=np.intp)  # geom -> foot (n: none)
        slot[self.feet] = np.arange(len(self.feet))
        self._slot = slot.tolist()

    def update(self, data: mujoco.MjData) -> None:
        """One row: after each control step."""
        k = self.k % len(self.t)
        self.t[k] = data.time
        self.zaxis[k] = data.xmat[self.trunk, 6:9]  # roll and pitch from it when read
        self.foot[k] = data.geom_xpos[self.feet]
        row, edge = self.touch[k], self.edge[k]
        row[:] = False
        edge[:] = False
        n = data.ncon
        if n:
            slot, nf = self._slot, len(self.feet)
            geoms = data.contact.geom[:n]
            for c, g in enumerate(geoms.ravel().tolist()):
                if slot[g] < nf:
                    row[slot[g]] = True
                    if abs(float(data.contact.frame[c // 2, 2])) < TRIP_NORMAL_Z:
                        edge[slot[g]] = True
        self.k += 1

    def _ordered(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        n = len(self.t)
        idx = np.arange(self.k - min(self.k, n), self.k) % n
        self._idx = idx
        z = self.zaxis[idx]
        rp = np.stack([np.arctan2(z[:, 1], z[:, 2]), np.arcsin(np.clip(-z[:, 0], -1.0, 1.0))],
                      axis=1)
        return self.t[idx], rp, self.foot[idx], self.touch[idx]

    def explain(self, time_s: float, reason: str, events: Sequence[Any], pusher: Any,
                ) -> dict[str, Any]:
        """``summary["fall"]``: {time_s, cause (``CAUSES``), detail (one line), evidence}.

        events: the run's collision events (``CollisionEvent``); pusher: the
        ``randomize.Pusher`` or None."""
        since = time_s - WINDOW_S
        t, rp, foot, touch = self._ordered()
        edge = self.edge[self._idx]
        keep = t >= since - 1e-9
        t, rp, foot, touch, edge = t[keep], rp[keep], foot[keep], touch[keep], edge[keep]
        triggers: list[tuple[float, str, str]] = []
        hit = next((e for e in reversed(events) if e.last_touch >= since), None)
        collision = None
        if hit is not None:
            collision = {"time_s": round(hit.time, 4), "body": hit.body,
                         "obstacle": hit.obstacle, "bodies": list(hit.bodies)}
            triggers.append((hit.time, "collision",
                             f"{hit.body} hit {hit.obstacle} at {hit.time:.2f} s"))
        push = None
        if pusher is not None and pusher.last_t is not None and pusher.last_t >= since:
            push = {"time_s": round(pusher.last_t, 4), "force_n": round(pusher.last_force_n, 2)}
            dv = getattr(pusher, "last_dv_mps", None)
            size = f"{pusher.last_force_n:.0f} N"
            if dv is not None:
                push["velocity_mps"] = round(dv, 3)
                size = f"{dv:.2f} m/s"
            triggers.append((pusher.last_t, "push", f"a {size} push at {pusher.last_t:.2f} s"))
        off = np.maximum(np.abs(rp[:, 0]), np.abs(rp[:, 1])) if len(t) else np.zeros(0)
        early = np.flatnonzero((off >= UNSTABLE_TILT_RAD) & (t < time_s - FALL_TAIL_S))
        unstable = None
        if early.size:
            k = int(early[0])
            unstable = {"time_s": round(float(t[k]), 4), "tilt_rad": round(float(off[k]), 4)}
            triggers.append((float(t[k]), "unstable",
                             f"the trunk was {float(off[k]):.2f} rad off level at {t[k]:.2f} s, "
                             f"{time_s - float(t[k]):.2f} s before the fall"))
        tripped = np.argwhere(touch & edge)
        trip = None
        if len(tripped):
            k, f = (int(v) for v in tripped[0])
            trip = {"time_s": round(float(t[k]), 4), "foot": self.names[f]}
            triggers.append((float(t[k]), "trip",
                             f"{self.names[f]} struck an edge at {t[k]:.2f} s"))
        slip = _slip(t, foot, touch & ~edge)  # a foot on the ground slides; at an edge, trips
        if slip is not None and slip["speed_m_s"] > SLIP_M_S:
            triggers.append((slip["onset_s"], "slip",
                             f"{self.names[slip['foot']]} slid at {slip['speed_m_s']:.2f} m/s "
                             f"at {slip['time_s']:.2f} s (sliding from {slip['onset_s']:.2f} s)"))
        tilt = np.arccos(np.clip(np.cos(rp[:, 0]) * np.cos(rp[:, 1]), -1.0, 1.0))
        rate = float(np.polyfit(t - t[0], tilt, 1)[0]) if len(t) >= 3 else 0.0
        evidence = {"reason": reason, "window_s": WINDOW_S, "last_collision": collision,
                    "last_push": push,
                    "max_slip_m_s": None if slip is None else round(slip["speed_m_s"], 4),
                    "slip_foot": None if slip is None else self.names[slip["foot"]],
                    "tilt_rad_start": round(float(tilt[0]), 4) if len(t) else None,
                    "tilt_rad_end": round(float(tilt[-1]), 4) if len(t) else None,
                    "tilt_rate_rad_s": round(rate, 4),
                    "roll_pitch_rad_end": [round(float(v), 4) for v in rp[-1]] if len(t) else None,
                    "unstable": unstable, "trip": trip}
        if triggers:
            when, cause, detail = min(triggers)
        elif rate > TILT_RATE_RAD_S:
            cause = "tilt"
            detail = (f"trunk tilt rose {float(tilt[0]):.2f} -> {float(tilt[-1]):.2f} rad over "
                      f"the last {t[-1] - t[0]:.1f} s")
        else:
            cause, detail = "unknown", f"no collision, push, slip or tilt trend in {WINDOW_S} s"
        return {"time_s": round(time_s, 4), "cause": cause, "detail": detail,
                "evidence": evidence}


def _slip(t: np.ndarray, foot: np.ndarray, touch: np.ndarray) -> dict[str, Any] | None:
    """{foot, speed_m_s, time_s} of the fastest horizontal foot motion between two control
    steps with the foot touching the ground (a MuJoCo contact) at both, None when no foot
    touched twice running."""
    if len(t) < 2:
        return None
    both = touch[1:] & touch[:-1]
    if not both.any():
        return None
    dt = np.maximum(np.diff(t), 1e-9)[:, None]
    speed = np.where(both, np.hypot(*np.moveaxis(np.diff(foot[..., :2], axis=0), -1, 0)) / dt,
                     -1.0)
    k, f = np.unravel_index(int(np.argmax(speed)), speed.shape)
    onset = np.flatnonzero((speed > SLIP_ONSET_M_S).any(axis=1))
    return {"foot": int(f), "speed_m_s": float(speed[k, f]), "time_s": float(t[k + 1]),
            "onset_s": float(t[onset[0] + 1]) if onset.size else float(t[k + 1])}
