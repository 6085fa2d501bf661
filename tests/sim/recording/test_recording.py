"""Recordings: verifiable by rerun, laid out on the frame tree, and ``inspect`` reads them back."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from trailblaze.resources import SCENARIOS_DIR
from trailblaze.sim.cli import main
from trailblaze.sim.recording.writer import Recorder, read_summary

ROOT = Path(__file__).resolve().parents[3]
QUICK = SCENARIOS_DIR / "quick.yaml"
RERUN = Path(sys.executable).parent / "rerun"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("rec")
    argv = ["run", str(QUICK), "--explorer", "frontier", "--locomotion", "planar", "--rrd",
            str(d / "run.rrd"), "--summary", str(d / "summary.json"), "--no-progress"]
    assert main(argv) == 0
    return d


def test_recording_verifies(run_dir: Path) -> None:
    proc = subprocess.run([str(RERUN), "rrd", "verify", str(run_dir / "run.rrd")],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_inspect_json_is_the_summary(run_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["inspect", str(run_dir / "run.rrd"), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads((run_dir / "summary.json").read_text())


def test_inspect_table(run_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["inspect", str(run_dir / "run.rrd")]) == 0
    out = capsys.readouterr().out
    summary = json.loads((run_dir / "summary.json").read_text())
    assert "status" in out and summary["status"] in out
    assert str(summary["decisions"]) in out and summary["scenario_sha256"] in out


def test_entities_follow_the_frame_tree(run_dir: Path) -> None:
    paths, timelines = set(), set()
    for chunk in RrdReader(str(run_dir / "run.rrd")).stream():
        paths.add(chunk.entity_path.strip("/"))
        timelines.update(chunk.timeline_names)
    for p in ("world/arena/floor", "world/arena/cylinders", "world/arena/walls",
              "world/robot/trunk", "world/robot/trunk/bodies/boxes",  # planar: rigid
              "world/robot/trunk/bodies/spheres", "world/robot/lidar",
              "world/map", "world/frontiers", "world/graph/edges", "world/path",
              "world/decision/a_pi", "world/decision/a_sigma", "map/occupancy",
              "metrics/coverage", "metrics/interventions", "metrics/collisions",
              "summary", "scenario"):
        assert p in paths, p
    assert {"sim_time", "decision"} <= timelines


def test_body_poses_at_the_configured_rate(run_dir: Path) -> None:
    """The trunk's poses (which carry the planar robot's bodies) at the body pose rate."""
    summary = json.loads((run_dir / "summary.json").read_text())
    rows = sum(len(c) for c in RrdReader(str(run_dir / "run.rrd")).stream()
               if c.entity_path.strip("/") == "world/robot/trunk")
    expected = summary["sim_time_s"] * 25.0  # quick.yaml: body_pose_rate_hz 25
    assert 0.9 * expected <= rows <= 1.1 * expected + 2


def test_inspect_rejects_bad_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["inspect", str(tmp_path / "missing.rrd")]) == 2
    assert "no such file" in capsys.readouterr().err
    junk = tmp_path / "junk.rrd"
    junk.write_bytes(b"not a recording")
    assert main(["inspect", str(junk)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(junk) in err


def test_summary_round_trip_exact(tmp_path: Path) -> None:
    summary = {"coverage": 0.1 + 0.2, "coverage_at_decision": [1 / 3, 2 / 3], "status": "x"}
    rec = Recorder(tmp_path / "r.rrd")
    rec.log_summary({"status": "stale"})
    rec.log_summary(summary)
    rec.close()
    assert read_summary(tmp_path / "r.rrd") == summary
    empty = Recorder(tmp_path / "e.rrd")
    empty.close()
    with pytest.raises(ValueError, match="no summary"):
        read_summary(tmp_path / "e.rrd")


def test_gnn_run_records_probabilities_and_attention(tmp_path: Path) -> None:
    """A checkpoint path as explorer: its identity in the summary, its outputs in the file."""
    import dataclasses
    import hashlib

    import torch

    from trailblaze.policy.learn.config import TrainConfig
    from trailblaze.policy.learn.training import net_config_for
    from trailblaze.policy.model.checkpoints import save_checkpoint
    from trailblaze.policy.model.networks import ActorCritic

    cfg = TrainConfig(observation="trailblaze")
    net = net_config_for(cfg)
    torch.manual_seed(0)
    ckpt = tmp_path / "untrained.pt"
    save_checkpoint(ActorCritic(net), {"net": dataclasses.asdict(net), "observation":
                                       "trailblaze", "max_frontiers": cfg.max_frontiers,
                                       "k": 3}, ckpt)
    rrd, out = tmp_path / "run.rrd", tmp_path / "s.json"
    argv = ["run", str(QUICK), "--explorer", str(ckpt), "--locomotion", "planar",
            "--max-decisions", "3", "--rrd", str(rrd), "--summary", str(out), "--no-progress"]
    assert main(argv) == 0
    s = json.loads(out.read_text())
    assert s["explorer"] == str(ckpt.resolve()) and s["decisions"] == 3
    assert s["checkpoint"]["sha256"] == hashlib.sha256(ckpt.read_bytes()).hexdigest()
    rows: dict[str, int] = {}
    for chunk in RrdReader(str(rrd)).stream():
        rows[chunk.entity_path.strip("/")] = rows.get(chunk.entity_path.strip("/"), 0) + len(
            chunk)
    assert rows.get("policy/probs") == 3 and rows.get("world/graph/edges") == 3


def test_recording_and_summary_carry_the_scenario_as_run(tmp_path: Path) -> None:
    """Overrides from the command line are in both: the file text alone would not re-run it."""
    from trailblaze.sim.recording.writer import SCENARIO_ENTITY
    from trailblaze.sim.scenario.loading import parse_scenario

    rrd = tmp_path / "run.rrd"
    argv = ["run", str(QUICK), "--explorer", "frontier", "--locomotion", "planar", "--seed", "77",
            "--max-decisions", "3", "--rrd", str(rrd), "--no-progress"]
    assert main(argv) == 0
    summary = read_summary(rrd)
    again = parse_scenario(summary["scenario_effective"], "summary")
    assert again.seed == 77 and again.limits.max_decisions == 3 and again.locomotion == "planar"
    texts = []
    for chunk in RrdReader(str(rrd)).stream():
        if chunk.entity_path.strip("/") == SCENARIO_ENTITY:
            batch = chunk.to_record_batch()
            col = [n for n in batch.schema.names if n.endswith("TextDocument:text")][0]
            texts += [v for row in batch.column(col).to_pylist() if row for v in row]
    assert texts and QUICK.read_text().strip() in texts[-1]
    assert "# seed: 77" in texts[-1] and "#   max_decisions: 3" in texts[-1]


def test_bar_chart_columns_read_back_as_the_logged_charts(tmp_path: Path) -> None:
    """``record_data.BarChartRows`` (the action probabilities, sent as columns) writes what a
    ``log`` of ``rr.BarChart`` per row writes: the same rows, times and values."""
    import numpy as np
    import rerun as rr

    from trailblaze.sim.recording import entities as rd
    from trailblaze.sim.recording.reader import read_recording

    probs = np.random.default_rng(0).dirichlet(np.ones(9), size=7)
    paths = {}
    for how in ("log", "columns"):
        rec = rr.RecordingStream("trailblaze", recording_id=f"bars-{how}")
        paths[how] = tmp_path / f"{how}.rrd"
        rec.save(str(paths[how]))
        if how == "log":
            for k, p in enumerate(probs):
                rec.set_time("sim_time", duration=0.5 * k)
                rec.set_time("decision", sequence=k)
                rec.log("policy/probs", rr.BarChart(p))
        else:
            cols = rd.ArchetypeColumns()
            for k, p in enumerate(probs):
                cols.add("policy/probs", rd.BarChartRows, 0.5 * k, k, values=p[None])
            cols.send(rec)
        rec.flush()
        rec.disconnect()
    a, b = (read_recording(paths[h], ("policy/probs",)) for h in ("log", "columns"))
    assert a.rows["policy/probs"].keys() == b.rows["policy/probs"].keys()
    for column, values in a.rows["policy/probs"].items():
        assert values == b.rows["policy/probs"][column], column
    assert len(b.column("policy/probs", next(c for c in b.rows["policy/probs"]
                                              if "values" in c))) == 7


def test_the_recorder_flushes_every_so_many_decisions_or_every_second(monkeypatch) -> None:
    """``record_data.FlushClock``: due at multiples of FLUSH_DECISIONS, and once FLUSH_WALL_S
    of wall time passed since the last send (a live viewer lags at most that)."""
    from trailblaze.sim.recording import entities as rd

    now = [100.0]
    monkeypatch.setattr(rd.time, "monotonic", lambda: now[0])
    clock = rd.FlushClock()
    assert clock.due(rd.FLUSH_DECISIONS) and clock.due(0)
    assert not any(clock.due(d) for d in range(1, rd.FLUSH_DECISIONS))
    now[0] += rd.FLUSH_WALL_S
    assert clock.due(7)
    clock.reset()
    assert not clock.due(7)


def test_a_rigid_robot_is_drawn_once_in_the_trunk_frame(tmp_path: Path) -> None:
    """Planar: every geom is welded to the trunk, so the bodies are logged once, static,
    under ``world/robot/trunk`` in its frame, and no pose per sample; composed with the
    trunk's recorded pose they sit where MuJoCo has them (checked at a second, turned pose).
    Legged robots keep their per-pose bodies (``test_body_poses_at_the_configured_rate``)."""
    import mujoco

    from trailblaze.sim.go1 import constants as C
    from trailblaze.sim.recording.reader import read_recording
    from trailblaze.sim.recording.writer import Recorder, RobotGeoms
    from trailblaze.sim.world.arena import build_arena
    from trailblaze.sim.world.assembly import build_world
    from trailblaze.sim.world.spec import ArenaSpec

    arena = build_arena(ArenaSpec(size_m=(6.0, 6.0)), np.random.default_rng(0))
    model, data, _ = build_world(arena, "planar", (2.5, 2.5), 0.3)
    trunk = model.body(C.TRUNK_BODY).id
    geoms = RobotGeoms(model, C.ROBOT_GEOM_GROUP, trunk)
    assert geoms.rigid and not RobotGeoms(model, C.ROBOT_GEOM_GROUP).rigid
    legged, ldata, _ = build_world(arena, "legged", (2.5, 2.5), 0.0)
    lg = RobotGeoms(legged, C.ROBOT_GEOM_GROUP, legged.body(C.TRUNK_BODY).id)
    assert not lg.rigid
    lrec = Recorder(tmp_path / "legged.rrd")
    for t in range(3):  # jointed legs: the bodies' world poses at every sample
        lrec.set_time(float(t), t)
        lrec.log_robot(ldata, lg)
    lrec.close()
    boxes = read_recording(tmp_path / "legged.rrd", ("world/robot/bodies/boxes",))
    assert len(boxes.column("world/robot/bodies/boxes", "Boxes3D:centers")) >= 3
    rec = Recorder(tmp_path / "r.rrd")
    joints = [model.joint(n).qposadr[0] for n in ("planar_x", "planar_y", "planar_yaw")]
    for t, (dx, dy, yaw) in enumerate([(0.0, 0.0, 0.0), (0.7, -0.4, 1.1)]):
        data.qpos[joints] = (dx, dy, yaw)
        mujoco.mj_forward(model, data)
        rec.set_time(float(t), t)
        rec.log_robot(data, geoms)
        rec.add_trail_point(data.xpos[trunk], data.xquat[trunk])
    rec.close()
    ents = ("world/robot/trunk/bodies/boxes", "world/robot/trunk", "world/robot/bodies/boxes")
    got = read_recording(tmp_path / "r.rrd", ents)
    assert ents[2] not in got.rows
    local = np.asarray(got.column(ents[0], "Boxes3D:centers")[-1])
    pos = np.asarray(got.column(ents[1], "Transform3D:translation")[-1]).reshape(3)
    x, y, z, w = np.asarray(got.column(ents[1], "Transform3D:quaternion")[-1]).reshape(4)
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.array([w, x, y, z]))
    assert len(local) == len(geoms.boxes) > 1
    world = local @ rot.reshape(3, 3).T + pos
    assert np.allclose(world, data.geom_xpos[geoms.boxes], atol=1e-5)


def test_strips_built_in_numpy_equal_the_sdk_s_conversion() -> None:
    """``record_data.strips_column``: the graph's (E, 2, 3) edge arrays and lists of (n, 3)
    strips, empty ones too, as the same arrow array as ``LineStrips3D.columns`` makes."""
    import rerun as rr

    from trailblaze.sim.recording import entities as rd

    rng = np.random.default_rng(0)
    batches = [rng.normal(size=(5, 2, 3)), [rng.normal(size=(7, 3))], rng.normal(size=(0, 2, 3)),
               [rng.normal(size=(1, 3)), rng.normal(size=(4, 3))]]
    flat = [s for b in batches for s in b]
    want = next(iter(rr.LineStrips3D.columns(strips=flat))).as_arrow_array()
    got = rd.strips_column(batches).as_arrow_array()
    assert got.equals(want) and len(got) == 5 + 1 + 0 + 2
    with pytest.raises(ValueError, match=r"\(E, k, 3\)"):
        rd.strips_column([rng.normal(size=(4, 3))])  # one strip or four? say which


@pytest.mark.parametrize("kind", ["slope", "steps", "rough"])
def test_uneven_ground_is_drawn_and_obstacles_stand_on_it(tmp_path: Path, kind: str) -> None:
    """The recording draws the ground the physics has, and each obstacle where the model puts
    it (``Arena.placed``): a flat floor under a slope would show blocks floating or sunk."""
    from trailblaze.resources import shipped_scenarios
    from trailblaze.sim.episode.runner import build_setting
    from trailblaze.sim.recording.reader import read_recording
    from trailblaze.sim.scenario.loading import load_scenario, override

    path = shipped_scenarios()["realism/rough"]
    rrd = tmp_path / "run.rrd"
    assert main(["run", str(path), "--set", f"arena.terrain.kind={kind}", "--max-decisions",
                 "1", "--rrd", str(rrd), "--no-progress"]) == 0
    arena = build_setting(override(load_scenario(path), {"arena.terrain.kind": kind}))[0]
    ents = ("world/arena/floor", "world/arena/boxes", "world/arena/cylinders")
    rec = read_recording(rrd, ents)
    verts = np.array(rec.column(ents[0], "Mesh3D:vertex_positions")[-1])
    for x, y, z in verts[:: max(1, len(verts) // 50)]:
        assert z == pytest.approx(arena.ground.height_at(x, y), abs=2e-6)  # float32
    lo, hi = arena.ground.z_range()
    assert verts[:, 2].max() > 0.5 * hi + 0.5 * lo  # not flat
    cyls, boxes, _ = arena.placed()
    close = {"rtol": 1e-6, "atol": 2e-6}  # the recording stores float32
    np.testing.assert_allclose(rec.column(ents[1], "Boxes3D:centers")[-1], boxes[:, :3], **close)
    np.testing.assert_allclose(rec.column(ents[1], "Boxes3D:half_sizes")[-1], boxes[:, 3:],
                               **close)
    np.testing.assert_allclose(rec.column(ents[2], "Cylinders3D:centers")[-1],
                               cyls[:, [0, 1, 3]], **close)
    tops = boxes[:, 2] + boxes[:, 5]
    for (x, y), top in zip(boxes[:, :2], tops, strict=True):  # the block's top over its ground
        assert top == pytest.approx(arena.ground.height_at(x, y)
                                    + arena.spec.obstacles.boxes.height_m)
