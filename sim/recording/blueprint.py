"""The Rerun viewer's default layout of a run recording, and the entities it names that the
recorder writes and ``readback`` reads (entity paths: ``trailblaze.sim.recording.writer``)."""

from __future__ import annotations

import rerun.blueprint as rrb

from trailblaze.sim.recording.entities import EVENTS_ENTITY

APPLICATION_ID = "trailblaze"
SUMMARY_ENTITY = "summary"
"""The run's summary JSON (static text)."""
SCENARIO_ENTITY = "scenario"
"""The scenario file's text, then the scenario as run (static text)."""


def blueprint() -> rrb.Blueprint:
    """Default viewer layout: 3D world left; map image, action probabilities, time series
    (coverage, beside it in a tab the pose error and scan-match corrections) and the events log (click a line to jump to it), summary and scenario texts on the right."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(name="world", origin="world"),
            rrb.Vertical(
                rrb.Spatial2DView(name="map", origin="map"),
                rrb.Horizontal(  # coverage is 0..1, the counts grow into the hundreds
                    rrb.Tabs(
                        rrb.TimeSeriesView(name="coverage", origin="metrics",
                                           contents="$origin/coverage"),
                        # With a pose estimate: its error at each mapped scan and, with scan
                        # matching, each correction (metres; empty on ground truth).
                        rrb.TimeSeriesView(name="pose error, scan-match correction",
                                           origin="metrics",
                                           contents=["$origin/pose_error_m",
                                                     "$origin/scan_match_correction_m"]),
                    ),
                    rrb.TimeSeriesView(
                        name="decisions, interventions, collisions, frontiers", origin="metrics",
                        contents=["$origin/decisions", "$origin/interventions",
                                  "$origin/collisions", "$origin/frontiers"]),
                ),
                rrb.Horizontal(
                    rrb.BarChartView(name="action probabilities", origin="policy/probs"),
                    rrb.Tabs(
                        rrb.TextLogView(name="events", origin=EVENTS_ENTITY),
                        rrb.TextDocumentView(name="summary", origin=SUMMARY_ENTITY),
                        rrb.TextDocumentView(name="scenario", origin=SCENARIO_ENTITY),
                    ),
                ),
                row_shares=[3, 2, 2],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )
