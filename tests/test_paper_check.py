"""``python -m snake paper-check``: the measures behind the claims on signals with known answers, the check
itself on the paper's model, and the section-5 takeover rule that makes Fig. 12 regular."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from snake.run.pipeline import PipelineSettings
from snake.run.runner import make_backend
from snake.run.simulate import pipeline_for, simulate
from snake.tools import paper_check
from snake.tools.paper_check import (
    CLAIMS,
    Runs,
    check,
    reversals,
    swing_cv,
    switch_order_period,
    tracking,
)

ROOT = Path(__file__).resolve().parents[1]


def test_reversals_of_a_sine_are_its_extrema_and_jitter_is_none():
    t = np.linspace(0.0, 20.0, 2001)
    times = reversals(np.sin(t), t)
    np.testing.assert_allclose(times, np.pi / 2 + np.pi * np.arange(times.size), atol=0.01)  # sample spacing
    assert times.size == 6
    rng = np.random.default_rng(0)
    jitter = rng.uniform(-0.004, 0.004, t.size)  # peak to peak at most 0.008 rad: below the 0.01 rad hysteresis
    assert reversals(0.5 + jitter, t).size == 0
    assert reversals(np.sin(t) + jitter, t).size == 6


def test_swing_cv_is_zero_for_a_periodic_swing_and_grows_with_irregular_gaps():
    t = np.linspace(0.0, 60.0, 6001)
    periodic = {"t": t, "phi": np.tile(np.sin(t)[:, None], (1, 6))}
    assert swing_cv(periodic) < 0.01
    chirp = {"t": t, "phi": np.tile(np.sin(0.02 * t**2)[:, None], (1, 6))}  # the gaps shrink with time
    assert swing_cv(chirp) > 0.2
    frozen = {"t": t, "phi": np.full((t.size, 6), 0.3)}
    assert np.isnan(swing_cv(frozen))


def test_switch_order_is_one_repeating_cycle_only_when_it_is():
    assert switch_order_period(np.array([0, 1, 2, 0, 1, 2, 0]), 3)
    assert switch_order_period(np.array([1, 2, 0, 1]), 3)
    assert not switch_order_period(np.array([0, 2, 0, 2, 1]), 3)  # a group skipped, then back
    assert not switch_order_period(np.array([0, 1]), 3)  # not every group has had the role


def test_tracking_wraps_the_heading_error():
    t = np.linspace(0.0, 20.0, 201)
    omega_d = np.zeros((t.size, 3))
    omega = omega_d.copy()
    omega[:, 2] = 2 * np.pi - 1e-4  # one turn ahead: no error but 1e-4 rad
    omega[:, 0] = 2e-4
    pos, heading = tracking({"t": t, "omega": omega, "omega_d": omega_d})
    assert pos == pytest.approx(2e-4) and heading == pytest.approx(1e-4, rel=1e-6)


def test_the_check_on_the_papers_model_reports_every_claim_and_exits_by_them(tmp_path, cli_in_process):
    rows = check(Runs())
    assert [r["claim"] for r in rows] == [c.id for c in CLAIMS]
    held = {r["claim"]: r["holds"] for r in rows}
    # the claims the paper's equations reproduce as they are (docs/paper-check.md)
    for claim in ("fig7-singular-stop", "fig8-rigid", "fig8-rolls-move", "fig8-tracks", "fig9-tracks",
                  "fig10-tracks", "fig11-rolls-carry", "fig12-tracks", "case3-last-link", "angle-limits",
                  "fig12-spacing", "fig12-order", "fig12-alternates"):
        assert held[claim], claim
    # the command in a new interpreter, run in an empty directory: it writes nothing unless asked
    done = subprocess.run([sys.executable, "-m", "snake", "paper-check", "--json", "--quiet", "--claim",
                           "fig8-rigid", "--claim", "fig12-alternates"], capture_output=True, text=True,
                          timeout=600, cwd=tmp_path,
                          env={**os.environ, "MUJOCO_GL": "egl", "PYTHONPATH": str(ROOT)})
    assert done.returncode == 0, done.stderr
    assert [r["claim"] for r in json.loads(done.stdout)] == ["fig8-rigid", "fig12-alternates"]
    assert list(tmp_path.iterdir()) == []
    failing = cli_in_process("paper-check", "--quiet", "--claim", "angle-limits", cwd=ROOT)
    assert failing.returncode == (0 if held["angle-limits"] else 1), failing.stderr


def test_paper_check_writes_nothing_unless_asked_and_refuses_unknown_claims(tmp_path, cli_in_process):
    """In this process (snake.cli.main), in an empty directory; the command in a new interpreter writing nothing
    is test_the_check_on_the_papers_model_reports_every_claim_and_exits_by_them's."""
    done = cli_in_process("paper-check", "--quiet", "--claim", "nope", cwd=tmp_path)
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1 and "nope" in done.stderr
    ran = cli_in_process("paper-check", "--quiet", "--claim", "fig8-rigid", cwd=tmp_path)
    assert ran.returncode == 0, ran.stderr
    assert list(tmp_path.iterdir()) == []


def test_the_cycle_takeover_makes_fig12_regular_and_keeps_it_exact():
    """takeover = "cycle": the next group in order that is above the threshold, else keep the motion group. On the
    paper's model every section-5 claim of regularity holds: one repeating order, no switch within 0.1 s of the
    one before, at least 10 switches, exact tracking, det(A^T A) far from zero."""
    runs = Runs()
    scenario = runs.scenario("fig12", takeover="cycle")
    log = simulate(scenario, make_backend("kinematic", scenario),
                   pipeline=pipeline_for(scenario, PipelineSettings.bare()), progress=False)
    times = log["switch_times"]
    assert times.size >= 10
    assert np.diff(np.concatenate([[0.0], times])).min() >= 0.1
    assert switch_order_period(paper_check._groups_after_switches(log), 3)
    assert tracking(log)[0] < paper_check.TRACK_TOL
    assert log["det_ATA"].min() >= paper_check.SINGULAR


def test_the_readings_table_runs_each_combination_against_every_claim(monkeypatch):
    """Two takeover readings and one limits setting: two combinations, each a full check; only 'cycle' keeps
    section 5's regularity claims, and the table marks the default combination."""
    from snake.tools import paper_readings

    monkeypatch.setattr(paper_readings, "READINGS", {
        "limits": {"avoid": ((), {"limits": "avoid"})},
        "takeover": {"cycle": (("fig12",), {"takeover": "cycle"}), "best": (("fig12",), {"takeover": "best"})},
    })
    monkeypatch.setattr(paper_readings, "DEFAULT", {"limits": "avoid", "takeover": "cycle"})
    rows = paper_readings.reading_rows()
    by_takeover = {r["takeover"]: r for r in rows}
    assert set(by_takeover) == {"cycle", "best"}
    assert "fig12-spacing" not in by_takeover["cycle"]["failing"]
    assert "fig12-spacing" in by_takeover["best"]["failing"]
    assert by_takeover["cycle"]["held"] > by_takeover["best"]["held"]
    text = paper_readings.readings_table(rows)
    assert "**cycle**" in text and text.index("**cycle**") < text.index("| avoid | best |")
