"""A legged run that really falls says what preceded it, in the summary and on the timeline."""

from __future__ import annotations

from pathlib import Path

from trailblaze import contracts as C
from trailblaze.sim.episode.runner import run_scenario
from trailblaze.sim.gate.report import ended_where
from trailblaze.sim.realism.falls import CAUSES
from trailblaze.sim.recording.events import event_table
from trailblaze.sim.recording.reader import read_recording

PUSH = {"force_n": [300.0, 300.0], "interval_s": [1.5, 1.5], "duration_s": 0.2}


def test_a_big_push_falls_and_the_summary_and_recording_name_the_push(quick_scenario,
                                                                       tmp_path: Path) -> None:
    sc = quick_scenario("frontier", "legged", seed=0, decisions=10, randomize__push=PUSH)
    rrd = tmp_path / "fall.rrd"
    s = run_scenario(sc, rrd_path=rrd, handle_signals=False).summary
    assert s["status"] == "fell", s["reason"]
    fall = s["fall"]
    assert fall is not None and fall["cause"] == "push" and fall["cause"] in CAUSES
    assert fall["time_s"] == round(s["sim_time_s"], 4)
    push = fall["evidence"]["last_push"]
    assert push["force_n"] == 300.0 and 0 < fall["time_s"] - push["time_s"] <= 1.0
    assert C.problems(s, C.RunSummary) == []
    table, source = event_table(read_recording(rrd, ("events",)))
    assert source == "recording"
    k = table["kind"].index("fall")
    assert abs(table["sim_time_s"][k] - fall["time_s"]) < 1e-6
    assert "cause: push (a 300 N push at" in table["what"][k]
    assert ended_where(s).startswith("fell at") and "cause push" in ended_where(s)


def test_a_run_that_does_not_fall_explains_nothing(quick_scenario) -> None:
    s = run_scenario(quick_scenario("frontier", "legged", seed=0, decisions=2),
                     handle_signals=False).summary
    assert s["status"] != "fell" and s["fall"] is None and ended_where(s) == ""


def test_the_cause_is_the_first_trigger_in_the_last_second(quick_scenario) -> None:
    from trailblaze.sim.episode import runner as R
    from trailblaze.sim.episode.summary import RunState
    from trailblaze.sim.world.collisions import CollisionEvent

    sc = quick_scenario("frontier", "legged", seed=0, decisions=1)
    arena, start, _, rng_sensing = R.build_setting(sc, sensing=True)
    st = RunState(sc, arena, start)
    robot = R.make_robot(st, None, None, rng_sensing)
    assert robot.walker.stand(1.5, robot.on_step) == "ok"  # a real second in the buffer
    now = float(robot.data.time)
    calm = st.fall_watch.explain(now, "test", [], None)
    assert calm["cause"] == "unknown" and calm["evidence"]["max_slip_m_s"] < 0.5

    def hit(t: float) -> CollisionEvent:
        return CollisionEvent(time=t, body="FR_hip", obstacle="cylinder_0",
                              position=(0.0, 0.0, 0.2), robot_geom=0, obstacle_geom=0,
                              bodies=("FR_hip",), last_touch=t + 0.05)

    old = st.fall_watch.explain(now, "test", [hit(now - 1.3)], None)
    assert old["cause"] == "unknown"  # over a second before: not what preceded it
    f = st.fall_watch.explain(now, "test", [hit(now - 1.3), hit(now - 0.4)], None)
    assert f["cause"] == "collision" and "FR_hip hit cylinder_0" in f["detail"]
    assert f["evidence"]["last_collision"]["time_s"] == round(now - 0.4, 4)
