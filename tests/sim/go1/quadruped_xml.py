"""A second quadruped, written by the tests as MJCF: not the shipped Go1 (other names, mass,
link lengths, hip offsets, motor actuators, a visual mesh whose file is absent)."""

from __future__ import annotations

from pathlib import Path

LEGS = {"FR": ("rf", 1.0, -1.0), "FL": ("lf", 1.0, 1.0), "RR": ("rh", -1.0, -1.0),
        "RL": ("lh", -1.0, 1.0)}
"""Our leg -> (the file's prefix, x sign, y sign)."""


def quadruped_xml(thigh: float = 0.24, calf: float = 0.25, hip_x: float = 0.21,
                  hip_y: float = 0.055, offset_y: float = 0.09, trunk_mass: float = 6.5,
                  foot_radius: float = 0.022, menagerie_names: bool = False) -> str:
    """MJCF text of the generated quadruped (lengths m, masses kg). ``menagerie_names``: its
    joints named as Menagerie's (FR_hip_joint, ...) and its feet unnamed, as in its A1."""
    legs = []
    for leg, (pre, sx, sy) in LEGS.items():
        legs.append(f"""
      <body name="{pre}_hip_link" pos="{sx * hip_x} {sy * hip_y} 0">
        <inertial pos="{-0.005 * sx} {0.006 * sy} 0" mass="0.75"
                  diaginertia="0.0006 0.0008 0.0005"/>
        <joint name="{pre}_haa" axis="1 0 0" range="-0.8 0.8" damping="1" armature="0.01"/>
        <geom type="cylinder" size="0.045 0.022" zaxis="0 1 0"/>
        <body name="{pre}_thigh_link" pos="0 {sy * offset_y} 0">
          <inertial pos="-0.003 {-0.02 * sy} {-0.04}" mass="1.1" diaginertia="0.006 0.006 0.0009"/>
          <joint name="{pre}_hfe" axis="0 1 0" range="-1.0 3.5" damping="2" armature="0.01"/>
          <geom type="box" size="0.018 0.013 {thigh / 2}" pos="0 0 {-thigh / 2}"/>
          <body name="{pre}_shank_link" pos="0 0 {-thigh}">
            <inertial pos="0.004 0 {-0.6 * calf}" mass="0.24" diaginertia="0.0019 0.0019 0.00005"/>
            <joint name="{pre}_kfe" axis="0 1 0" range="-2.7 -0.7" damping="2" armature="0.01"/>
            <geom type="capsule" size="0.011" fromto="0 0 -0.02 0 0 {-(calf - 0.03)}"/>
            <geom{'' if menagerie_names else f' name="{pre}_sole"'} type="sphere"
                  size="{foot_radius}" pos="0 0 {-calf}"/>
          </body>
        </body>
      </body>""")
        if menagerie_names:
            for ours, theirs in (("hip", "haa"), ("thigh", "hfe"), ("calf", "kfe")):
                legs[-1] = legs[-1].replace(f'"{pre}_{theirs}"', f'"{leg}_{ours}_joint"')
    # Motors limited by ctrlrange; with Menagerie's names, position servos by forcerange.
    act = ('<position name="{n}" joint="{jn}" kp="100" forcerange="{lo} {hi}"/>'
           if menagerie_names else
           '<motor name="{n}" joint="{jn}" gear="1" ctrlrange="{lo} {hi}"/>')
    acts = "\n".join(
        "    " + act.format(n=f"{pre}_{j}_act", jn=jn, lo=-lim, hi=lim)
        for leg, (pre, _, _) in LEGS.items()
        for j, ours, lim in (("haa", "hip", 28), ("hfe", "thigh", 28), ("kfe", "calf", 42))
        for jn in ([f"{leg}_{ours}_joint" if menagerie_names else f"{pre}_{j}"]))
    return f"""<mujoco model="generated_quadruped">
  <compiler angle="radian" meshdir="meshes"/>
  <asset><mesh name="torso_visual" file="torso.stl"/></asset>
  <worldbody>
    <body name="torso" pos="0 0 0.4">
      <freejoint name="float_base"/>
      <inertial pos="0.01 0 0" mass="{trunk_mass}" diaginertia="0.02 0.08 0.09"/>
      <geom name="torso_box" type="box" size="0.21 0.055 0.06"/>
      <geom name="torso_shell" type="mesh" mesh="torso_visual" contype="0" conaffinity="0"
            group="2"/>
      <site name="imu" pos="0.02 0 0.03"/>{''.join(legs)}
    </body>
  </worldbody>
  <actuator>
{acts}
  </actuator>
  <sensor><framequat name="imu_quat" objtype="site" objname="imu"/></sensor>
</mujoco>
"""


LEG_MAP = {leg: {"joints": [f"{pre}_haa", f"{pre}_hfe", f"{pre}_kfe"], "foot": f"{pre}_sole"}
           for leg, (pre, _, _) in LEGS.items()}
"""The ``robot.legs`` mapping of the generated quadruped."""


def write_quadruped(folder: Path, **kw: float | bool) -> Path:
    """Write the generated quadruped to ``folder/quadruped.xml``; its path."""
    path = folder / "quadruped.xml"
    path.write_text(quadruped_xml(**kw), encoding="utf-8")
    return path
