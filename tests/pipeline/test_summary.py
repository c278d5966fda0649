"""The sweep's summary CSV does not depend on the order in which a row's metrics were collected."""

from irs_lib.io.results import SUMMARY_COLUMNS_FIRST
from irs_lib.pipeline.sweeps import write_summary


def test_column_order_is_the_same_for_fresh_and_reused_rows(tmp_path):
    first = {c: i for i, c in enumerate(SUMMARY_COLUMNS_FIRST)}
    fresh = {**first, "rate_static_worst_bps_hz": 1.5, "ao_iterations": 3, "events": "a | b"}
    reused = dict(sorted(fresh.items()))          # metrics.json is read back with sorted keys
    assert list(fresh) != list(reused)
    a = write_summary([fresh], tmp_path / "a.csv").read_text()
    b = write_summary([reused], tmp_path / "b.csv").read_text()
    assert a == b
    header = a.splitlines()[0].split(",")
    assert header[:len(SUMMARY_COLUMNS_FIRST)] == SUMMARY_COLUMNS_FIRST
    assert header[len(SUMMARY_COLUMNS_FIRST):] == sorted(header[len(SUMMARY_COLUMNS_FIRST):])
