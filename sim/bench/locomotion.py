"""Locomotion benchmarks: physics throughput, real-time factors and neighbour-move statistics."""

from __future__ import annotations

import argparse
import json
import math
import time
import warnings

import mujoco
import numpy as np

from trailblaze.sim.go1 import constants as C
from trailblaze.sim.go1.model import RobotMode, flat_world_spec, place_robot
from trailblaze.sim.go1.walker import Walker, WalkerConfig

NEIGHBOURS: tuple[tuple[int, int], ...] = (
    (1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1),
)  # fmt: skip
CELL_M: float = 1.0  # neighbour spacing [m]
REGION_CELLS: int = 4  # random walk confined to |cell| <= REGION_CELLS
WALL_HALF_M: float = 6.0  # square arena walls at +-WALL_HALF_M [m]
N_RAYS: int = 360  # horizontal LiDAR scan per decision
RAY_CUTOFF_M: float = 20.0
MOVE_TIMEOUT_S: float = 10.0


def _world(mode: RobotMode) -> mujoco.MjSpec:
    """Flat floor with four walls (obstacle bits) and the robot attached with prefix go1/."""
    spec = flat_world_spec(mode, prefix="go1/")
    for i, (x, y, sx, sy) in enumerate(
        [
            (WALL_HALF_M, 0, 0.05, WALL_HALF_M),
            (-WALL_HALF_M, 0, 0.05, WALL_HALF_M),
            (0, WALL_HALF_M, WALL_HALF_M, 0.05),
            (0, -WALL_HALF_M, WALL_HALF_M, 0.05),
        ]
    ):
        spec.worldbody.add_geom(
            name=f"wall{i}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[x, y, 0.25],
            size=[sx, sy, 0.25],
            contype=C.OBSTACLE_CONTYPE,
            conaffinity=C.OBSTACLE_CONAFFINITY,
            group=C.WORLD_GEOM_GROUP,
        )
    return spec


class _Scanner:
    """360-ray horizontal scan from the lidar site (robot geom group excluded), one thread."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.model, self.data = model, data
        self.site = model.site("go1/" + C.LIDAR_SITE).id
        ang = np.linspace(0.0, 2.0 * math.pi, N_RAYS, endpoint=False)
        self.local = np.column_stack([np.cos(ang), np.sin(ang), np.zeros(N_RAYS)])
        self.group = np.ones(6, dtype=np.uint8)
        self.group[C.ROBOT_GEOM_GROUP] = 0
        self.geomid = np.zeros(N_RAYS, dtype=np.int32)
        self.dist = np.zeros(N_RAYS)

    def scan(self) -> np.ndarray:
        """Ranges [m] (-1 = no hit) of rays in the site's horizontal plane."""
        d = self.data
        vec = (self.local @ d.site_xmat[self.site].reshape(3, 3).T).ravel()
        mujoco.mj_multiRay(
            self.model, d, d.site_xpos[self.site], vec, self.group, True, -1,
            self.geomid, self.dist, None, N_RAYS, RAY_CUTOFF_M,
        )  # fmt: skip
        return self.dist


def _random_moves(
    mode: RobotMode, n_moves: int, rng: np.random.Generator, scan: bool
) -> dict[str, float]:
    """Run n_moves random neighbour moves; timing, accuracy and fall statistics."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = _world(mode).compile()
    data = mujoco.MjData(model)
    place_robot(model, data, 0.5, 0.5, 0.0, prefix="go1/")
    walker = Walker(model, data, mode, WalkerConfig(), prefix="go1/")
    scanner = _Scanner(model, data)
    cell = np.zeros(2, dtype=int)
    axial, diagonal, errors = [], [], []
    falls = timeouts = 0
    wall0 = time.perf_counter()
    cpu0 = time.process_time()
    sim0 = data.time
    for _ in range(n_moves):
        if scan:
            scanner.scan()
        options = [n for n in NEIGHBOURS if np.all(np.abs(cell + n) <= REGION_CELLS)]
        step = options[int(rng.integers(len(options)))]
        cell = cell + step
        target = (cell + 0.5) * CELL_M
        res = walker.walk_to([target], timeout_s=MOVE_TIMEOUT_S)
        if res.status == "fell":
            falls += 1
            place_robot(model, data, *target, 0.0, prefix="go1/")
            walker.reset_controller()
            continue
        if res.status == "timeout":
            timeouts += 1
        (diagonal if all(step) else axial).append(res.elapsed_s)
        errors.append(math.dist(res.xy, target))
    wall = time.perf_counter() - wall0
    cpu = time.process_time() - cpu0
    return {
        "rtf": (data.time - sim0) / wall,
        "rtf_cpu": (data.time - sim0) / max(cpu, 1e-9),
        "axial": float(np.median(axial)) if axial else math.nan,
        "diagonal": float(np.median(diagonal)) if diagonal else math.nan,
        "err_median": float(np.median(errors)) if errors else math.nan,
        "err_max": float(np.max(errors)) if errors else math.nan,
        "falls": float(falls),
        "timeouts": float(timeouts),
    }


def _physics_steps_per_s(seconds_sim: float = 10.0) -> float:
    """Physics steps per wall second while trotting at 0.4 m/s with the controller running."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = _world("legged").compile()
    data = mujoco.MjData(model)
    place_robot(model, data, 0.0, 0.0, 0.0, prefix="go1/")
    walker = Walker(model, data, "legged", WalkerConfig(), prefix="go1/")
    walker.gait.start()
    cmd = np.array([0.0, 0.0, 0.6])  # turn in place: stays inside the arena for any duration
    n = round(seconds_sim / walker.dt)
    t0 = time.perf_counter()
    for _ in range(n):
        walker.control_step(cmd)
    wall = time.perf_counter() - t0
    return n * walker.n_sub / wall


PLANAR_SETS = 5
"""Sets of 40 planar moves whose median real-time factor is the planar figure."""


def locomotion_benchmarks(full: bool = False) -> dict[str, float]:
    """Benchmark figures (one thread). full=True adds the 300-move no-fall run (minutes)."""
    rng = np.random.default_rng(12345)
    legged = _random_moves("legged", 40, rng, scan=True)
    # 40 planar moves take ~0.1 s: the median of five such sets (fresh worlds, each its own
    # moves) so that one slow tenth of a second on a shared machine does not make the figure.
    sets = [_random_moves("planar", 40, np.random.default_rng(rng.integers(2**32)), scan=True)
            for _ in range(PLANAR_SETS)]
    planar = {k: float(np.median([p[k] for p in sets])) for k in ("rtf", "rtf_cpu")}
    out = {
        "physics_steps_per_s": _physics_steps_per_s(),
        "real_time_factor_legged": legged["rtf"],
        "real_time_factor_planar": planar["rtf"],
        "real_time_factor_legged_cpu": legged["rtf_cpu"],
        "real_time_factor_planar_cpu": planar["rtf_cpu"],
        "move_time_axial_s_median": legged["axial"],
        "move_time_diagonal_s_median": legged["diagonal"],
        "arrival_error_m_median": legged["err_median"],
        "arrival_error_m_max": legged["err_max"],
        "falls_in_40_moves": legged["falls"],
        "timeouts_in_40_moves": legged["timeouts"],
    }
    if full:
        long = _random_moves("legged", 300, np.random.default_rng(300), scan=True)
        out["falls_in_300_moves"] = long["falls"]
        out["timeouts_in_300_moves"] = long["timeouts"]
        out["real_time_factor_legged_300"] = long["rtf"]
        out["arrival_error_m_median_300"] = long["err_median"]
        out["arrival_error_m_max_300"] = long["err_max"]
        out["move_time_axial_s_median_300"] = long["axial"]
        out["move_time_diagonal_s_median_300"] = long["diagonal"]
    return out


def main() -> None:
    """CLI: print the benchmark figures as JSON."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--full", action="store_true", help="include the 300-move no-fall run")
    args = parser.parse_args()
    print(json.dumps(locomotion_benchmarks(full=args.full), indent=2))


if __name__ == "__main__":
    main()
