"""benchmarks/reproduce.py: the per-stage times read off a ``dvc repro`` log."""

import json

from benchmarks.reproduce import stage_times, table


def test_a_stage_runs_from_its_line_to_the_next_and_the_last_to_the_end():
    log = [(0.5, "building .venv\n"), (12.0, "Running stage 'sweep@fig2':\n"), (13.0, "> python -m irs_lib sweep\n"),
           (40.0, "Stage 'sweep@fig3' didn't change, skipping\n"), (41.0, "Running stage 'notebook@fig2':\n")]
    setup, stages = stage_times(log, 50.0)
    assert setup == 12.0
    assert stages == [("sweep@fig2", 29.0), ("notebook@fig2", 9.0)]
    assert stage_times([(1.0, "nothing ran\n")], 3.0) == (3.0, [])


def test_the_table_gives_each_sweeps_points_and_their_summed_wall_time(tmp_path):
    """The computed points' wall times are summed; a point copied from another sweep is counted apart."""
    for pid, timing in (("a", {"wall_s": 2.0}), ("b", {"wall_s": 3.5}), ("c", {"wall_s": 9.0, "computed_in": "../x"})):
        (tmp_path / "results" / "fig2" / pid).mkdir(parents=True)
        (tmp_path / "results" / "fig2" / pid / "timing.json").write_text(json.dumps(timing))
    text = table(tmp_path, 10.0, [("sweep@fig2", 30.0), ("report", 10.0)], 50.0, "make reproduce")
    assert "| sweep@fig2 | 30 | 60% | 3 (1 copied) | 6 |" in text
    assert "| report | 10 | 20% |  |  |" in text
    assert "| set-up (before the first stage) | 10 | 20% | | |" in text and "**50** (0.8 min)" in text


def test_the_run_records_the_machine_speed_before_and_after(tmp_path, monkeypatch):
    """main writes the table with the loop's times measured before and after the command (here ``true``)."""
    from benchmarks import reproduce

    speeds = iter([[0.5, 0.6], [0.9, 1.1]])
    monkeypatch.setattr(reproduce, "loop_cpu_s", lambda: next(speeds))
    out = tmp_path / "reproduce.md"
    assert reproduce.main(["--repo", str(tmp_path), "--out", str(out), "--log", str(tmp_path / "log"), "true"]) == 0
    assert ("Machine speed: Python loop 0.50-0.60 s (2 runs of 1e+07 additions) before, "
            "Python loop 0.90-1.10 s (2 runs of 1e+07 additions) after.") in out.read_text()
