"""One velocity-command interface between the explorer's waypoints and any locomotion stack.

Every stack takes a body-frame twist command ``(vx [m/s], vy [m/s], wz [rad/s])`` (trunk
frame: x forward, y left, z up) once per control period ``dt`` [s] through
``control_step(cmd)``, which applies it for that period and steps the physics. The waypoint
follower (``Walker.walk_to``: a P controller on position, speed cap, slew limit, heading hold)
sits above that call and is shared, so the stacks differ only below the interface:

* ``raibert`` (the default): the Raibert-style trot with IK and joint PD of
  ``sim/go1/walker.py``, 50 Hz (``WalkerConfig.control_dt_s``): every result before the second
  stack was measured with it.
* ``mpc``: the convex-MPC stack of ``sim/go1/mpc.py`` (single rigid body, GRFs from an OSQP
  QP, stance forces through the leg Jacobians, swing legs on a foot trajectory), at the same
  50 Hz command rate.

Planar runs (``locomotion: planar``) have no legs: there the command drives the trunk's
velocity servos, optionally through the robot's fitted velocity tracking
(``robot.tracking``, ``sim/realism/tracking.py``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Literal, Protocol, get_args

import mujoco
import numpy as np

from trailblaze.sim.go1.description import GO1, RobotDescription
from trailblaze.sim.go1.model import RobotMode
from trailblaze.sim.go1.walker import Walker
from trailblaze.sim.go1.walker_config import MoveResult

Controller = Literal["raibert", "mpc"]
CONTROLLERS: tuple[str, ...] = get_args(Controller)


class VelocityStack(Protocol):
    """What a locomotion stack offers the run (both stacks are ``Walker``s)."""

    dt: float
    """Command period [s]: one ``control_step`` advances the simulation this much."""
    cmd: np.ndarray
    """The last body-frame command (vx, vy, wz) the follower sent."""

    def control_step(self, cmd: np.ndarray) -> None: ...

    def stand(self, duration_s: float, on_control_step: Callable[[], None] | None = None
              ) -> str: ...

    def walk_to(self, targets_xy: Sequence[Sequence[float] | np.ndarray], timeout_s: float,
                on_control_step: Callable[[], None] | None = None,
                heading_rad: float | None = None) -> MoveResult: ...

    def fall_reason(self) -> str | None: ...

    def pose(self) -> tuple[float, float, float]: ...

    def reset_controller(self) -> None: ...


def make_walker(model: mujoco.MjModel, data: mujoco.MjData, mode: RobotMode = "legged",
                controller: Controller = "raibert", prefix: str = "",
                robot: RobotDescription = GO1) -> Walker:
    """The locomotion stack ``controller`` for the robot ``prefix`` in ``model`` (``robot``:
    its figures, ``sim.go1.description``); planar mode is the same velocity servos for both
    (the controller only matters with legs)."""
    if controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}; one of {', '.join(CONTROLLERS)}")
    if controller == "mpc" and mode == "legged":
        from trailblaze.sim.go1.mpc import MpcWalker

        return MpcWalker(model, data, mode, prefix=prefix, robot=robot)
    return Walker(model, data, mode, prefix=prefix, robot=robot)
