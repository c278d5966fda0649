"""The rerun recording of a run reads back with the documented entities and timelines."""

import subprocess
import sys
from pathlib import Path

import pytest

from irs_lib.design.schemes import run_scheme
from irs_lib.io.run import write_run
from tests.conftest import system_for


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    params, _ = system_for("smoke.yaml")
    run = run_scheme(params)
    out = tmp_path_factory.mktemp("rec")
    write_run(out, run, 0.0, rrd=True)
    return out / "run.rrd", run


def test_rrd_reads_back_with_entities_and_timelines(recorded):
    import rerun as rr

    path, run = recorded
    reader = rr.chunk.RrdReader(str(path))
    entities, timelines, ao_rows = set(), set(), 0
    recordings = reader.recordings()
    assert len(recordings) == 1
    for rec in recordings:
        for chunk in reader.store(store=rec).stream().to_chunks():
            entities.add(str(chunk.entity_path))
            batch = chunk.to_record_batch()
            timelines.update(batch.schema.names)
            if str(chunk.entity_path) == "/world/trajectory/accepted":
                ao_rows += batch.num_rows
    for e in ("/world/scene/gn", "/world/scene/irs", "/world/scene/jammer/center", "/world/scene/jammer/uncertainty",
              "/world/scene/start", "/world/scene/end", "/world/scene/ground", "/world/trajectory/accepted",
              "/world/uav", "/plots/slot/power_w", "/plots/slot/sinr_worst_db", "/plots/ao/objective"):
        assert e in entities, (e, sorted(entities))
    assert any("ao_iteration" in t for t in timelines) and any("flight_time" in t for t in timelines)
    assert ao_rows == len(run.result.history)


def test_rrd_verify_passes(recorded):
    path, _ = recorded
    rerun_cli = Path(sys.executable).parent / "rerun"
    r = subprocess.run([str(rerun_cli), "rrd", "verify", str(path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
