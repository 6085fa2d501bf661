"""Does the MPC stack keep walking under actuation lag? The loop of ``scripts.lag_walk``
(``realism/hardware_like`` without its boxes: every realism knob, pushes included) walked by
``robot.controller``, with the trunk's largest tilt from level recorded.

    python -m scripts.mpc_lag_walk LAGS SEEDS [--controller mpc|raibert] [--set KEY=VALUE]

LAGS: comma-separated actuation lags [s]; SEEDS: ``A:B``. ``--set mpc.FIELD=VALUE`` replaces
a field of the MPC's settings (``MpcConfig``), e.g. ``--set mpc.mu=0.3``; any other
``--set KEY=VALUE`` overrides the scenario's field (``--set randomize.friction=[0.35,0.35]``).
Prints one line per run: ``ok`` or how it ended, the sim time walked and the peak tilt [rad].
"""

from __future__ import annotations

import argparse
import dataclasses
import math

import yaml

from scripts.lag_walk import LOOP
from trailblaze.sim.episode.runner import build_setting, make_robot
from trailblaze.sim.episode.summary import RunState
from trailblaze.sim.scenario.loading import load_scenario, override, resolve_scenario


def walk(lag: float, seed: int, controller: str, mpc_fields: dict, fields: dict) -> str:
    s = override(load_scenario(resolve_scenario("realism/hardware_like")),
                 {"seed": seed, "arena.obstacles.boxes.count": 0,
                  "robot.actuation.latency_s": lag, "robot.controller": controller, **fields})
    arena, start, _ = build_setting(s)
    robot = make_robot(RunState(s, arena, start), None, None)
    w = robot.walker
    if mpc_fields:
        w.mpc = dataclasses.replace(w.mpc, **mpc_fields)
        w._setup_qp()  # the friction pyramid, force bounds and weights are built into it
        w.reset_legged_state()
    trunk = w.trunk_id
    peak = [0.0]

    def on_step() -> None:
        robot.on_step()
        tilt = math.acos(max(-1.0, min(1.0, float(w.data.xmat[trunk, 8]))))
        peak[0] = max(peak[0], tilt)

    reason = w.stand(0.4, on_step)
    if reason != "ok":
        return f"fell while standing: {reason}"
    x0, y0, _ = w.pose()
    walked = 0.0
    for dx, dy in LOOP:
        res = w.walk_to([(x0 + dx, y0 + dy)], 20.0, on_step)
        walked += res.elapsed_s
        if res.status != "arrived":
            return f"{res.status}: {res.reason} ({walked:.1f} s, peak tilt {peak[0]:.3f})"
    return f"ok ({walked:.1f} s, peak tilt {peak[0]:.3f})"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("lags")
    ap.add_argument("seeds")
    ap.add_argument("--controller", default="mpc", choices=("mpc", "raibert"))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    a = ap.parse_args(argv)
    mpc_fields, fields = {}, {}
    for kv in a.set:
        key, _, val = kv.partition("=")
        if key.startswith("mpc."):
            mpc_fields[key[4:]] = yaml.safe_load(val)
        else:
            fields[key] = yaml.safe_load(val)
    lo, _, hi = a.seeds.partition(":")
    for lag in (float(v) for v in a.lags.split(",")):
        for seed in range(int(lo), int(hi) if hi else int(lo) + 1):
            out = walk(lag, seed, a.controller, mpc_fields, fields)
            print(f"lag {lag:g} s, seed {seed}: {out}", flush=True)


if __name__ == "__main__":
    main()
