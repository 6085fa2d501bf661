"""Log a simulated locomotion stack's velocity tracking as ``trailblaze calibrate`` reads it.

The legged Go1 on flat ground receives a random body-frame command profile (each axis held
0.8-2 s at a value drawn from [-0.5, 0.5] m/s, [-0.5, 0.5] m/s, [-1, 1] rad/s, a third of the
holds zero, the planar speed capped at 0.5 m/s, slew-limited like the waypoint follower's
2 m/s^2) through the stack's ``control_step``; the CSV holds the command and the trunk's
measured body velocity (velocimeter, gyro) every control step. The fit of that log is the
stack's own tracking, to set beside a real robot's (docs/LOCOMOTION.md).

    python -m scripts.tracking_log --controller mpc --seconds 60 --seed 0 --out runs/mpc.csv
    trailblaze calibrate runs/mpc.csv --out runs/mpc_tracking.yaml
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

import mujoco
import numpy as np

from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1.model import flat_world_spec, place_robot
from trailblaze.sim.go1.stack import CONTROLLERS, make_walker

LIMITS = (0.5, 0.5, 1.0)
ACCEL = (2.0, 2.0, 4.0)


def profile(seconds: float, dt: float, rng: np.random.Generator) -> np.ndarray:
    """(n, 3) slew-limited random step commands."""
    n = int(round(seconds / dt))
    raw = np.zeros((n, 3))
    for a in range(3):
        k = 0
        while k < n:
            hold = int(rng.uniform(0.8, 2.0) / dt)
            if rng.random() > 1.0 / 3.0:
                raw[k:k + hold, a] = rng.uniform(-LIMITS[a], LIMITS[a])
            k += hold
    speed = np.hypot(raw[:, 0], raw[:, 1])
    raw[:, :2] *= np.minimum(1.0, 0.5 / np.maximum(speed, 1e-9))[:, None]
    out = np.zeros_like(raw)
    cur = np.zeros(3)
    for k in range(n):
        step = np.clip(raw[k] - cur, -np.array(ACCEL) * dt, np.array(ACCEL) * dt)
        cur = cur + step
        out[k] = cur
    return out


def log_stack(controller: str, seconds: float, seed: int) -> tuple[np.ndarray, dict]:
    """Rows (t, cmd_vx, cmd_vy, cmd_wz, vx, vy, wz) and run facts (fell, wall time)."""
    model = flat_world_spec("legged", "go1/").compile()
    data = mujoco.MjData(model)
    place_robot(model, data, 0.0, 0.0, 0.0, "go1/")
    walker = make_walker(model, data, "legged", controller, prefix="go1/")  # type: ignore[arg-type]
    walker.reset_controller()
    walker.stand(0.5)
    s_vel = int(model.sensor("go1/" + C.SENSOR_VEL).adr[0])
    s_gyro = int(model.sensor("go1/" + C.SENSOR_GYRO).adr[0])
    cmds = profile(seconds, walker.dt, np.random.default_rng(seed))
    walker.gait.start()
    rows = []
    fell = None
    t0, c0 = time.perf_counter(), time.process_time()
    for k, cmd in enumerate(cmds):
        sd = data.sensordata
        rows.append((k * walker.dt, *cmd, float(sd[s_vel]), float(sd[s_vel + 1]),
                     float(sd[s_gyro + 2])))
        walker.control_step(cmd)
        fell = walker.fall_reason()
        if fell is not None:
            break
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sim = len(rows) * walker.dt
    arr = np.array(rows)
    err = arr[:, 4:7] - arr[:, 1:4]
    return arr, {"controller": controller, "fell": fell, "sim_s": round(sim, 2),
                 "real_time_factor": round(sim / wall, 2),
                 "real_time_factor_cpu": round(sim / cpu, 2),
                 "cpu_ms_per_control_step": round(1000.0 * cpu / max(1, len(rows)), 3),
                 "rms_error": [round(float(math.sqrt(np.mean(e * e))), 4) for e in err.T]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", choices=CONTROLLERS, default="raibert")
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args()
    rows, facts = log_stack(a.controller, a.seconds, a.seed)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    with a.out.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t", "cmd_vx", "cmd_vy", "cmd_wz", "vx", "vy", "wz"])
        w.writerows([[f"{v:.6f}" for v in r] for r in rows])
    print(facts)


if __name__ == "__main__":
    main()
