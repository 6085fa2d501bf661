"""Does the walker keep walking under actuation lag? A quick look without the explorer.

    python -m scripts.lag_walk LAGS SEEDS [ATTITUDE_GAIN]

``realism/hardware_like`` (every realism knob: noise, randomization, pushes, 1 cm rough floor)
without its boxes; per actuation lag in LAGS (comma-separated seconds) and seed in SEEDS
(``A:B``) the robot stands, then walks a 1 m x 0.6 m loop of six moves (sideways and diagonal
ones included) steering by its odometry. ATTITUDE_GAIN, if given, replaces the gain the
walker uses under lag (``WalkerConfig.lag_attitude_gain``); the lag-free gain is
``attitude_gain``. Prints one line per run: ``ok`` and the sim time walked, or how it ended.
"""

from __future__ import annotations

import dataclasses
import sys

from trailblaze.sim.episode.runner import build_setting, make_robot
from trailblaze.sim.episode.summary import RunState
from trailblaze.sim.scenario.loading import load_scenario, override, resolve_scenario

LOOP = ((1.0, 0.0), (1.0, 0.6), (0.0, 0.6), (0.0, 0.0), (1.0, 0.6), (0.0, 0.0))
"""The moves' targets relative to the start [m]."""


def walk(lag: float, seed: int, gain: float | None = None) -> str:
    s = override(load_scenario(resolve_scenario("realism/hardware_like")),
                 {"seed": seed, "arena.obstacles.boxes.count": 0,
                  "robot.actuation.latency_s": lag})
    arena, start, _ = build_setting(s)
    robot = make_robot(RunState(s, arena, start), None, None)
    w = robot.walker
    if gain is not None:
        w.cfg = dataclasses.replace(w.cfg, lag_attitude_gain=gain)
    reason = w.stand(0.4, robot.on_step)
    if reason != "ok":
        return f"fell while standing: {reason}"
    x0, y0, _ = w.pose()
    walked = 0.0
    for dx, dy in LOOP:
        res = w.walk_to([(x0 + dx, y0 + dy)], 20.0, robot.on_step)
        walked += res.elapsed_s
        if res.status != "arrived":
            return f"{res.status}: {res.reason}"
    return f"ok ({walked:.1f} s)"


def main(argv: list[str]) -> None:
    lags = [float(v) for v in argv[0].split(",")]
    a, _, b = argv[1].partition(":")
    gain = float(argv[2]) if len(argv) > 2 else None
    for lag in lags:
        for seed in range(int(a), int(b) if b else int(a) + 1):
            print(f"lag {lag:g} s, seed {seed}: {walk(lag, seed, gain)}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
