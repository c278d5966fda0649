"""The K jammers' figure: per D_m the per-slot worst rate versus K and the static worst case's certified bracket
(filled where the evaluation converged, open where the box budget ran out); a failed point marked at its K."""

import matplotlib.pyplot as plt
import numpy as np

from irs_lib.figures.jammers import converged, rate_vs_jammers, static_table
from tests.helpers.claims_tables import jammers_summary


def _with_static(df):
    df = df.assign(rate_static_worst_bps_hz=df["rate_per_slot_worst_bps_hz"] + 0.02,
                   rate_static_worst_lower_bound_bps_hz=df["rate_per_slot_worst_bps_hz"] + 0.01,
                   certify_converged=np.where(df["n_jammers"] == 1, "True", "False"))
    return df


def test_the_rates_the_static_brackets_and_their_flags():
    summary = _with_static(jammers_summary())
    assert list(converged(summary)) == [True, False, False] * 3
    summary.loc[summary["point"] == "proposed-irs_m_D20_K2", "status"] = "failed"
    fig = rate_vs_jammers(summary)
    left, right = fig.axes
    assert [t.get_text() for t in left.get_xticklabels()] == ["1", "2", "3"]
    lines = {ln.get_label(): ln for ln in left.get_lines()}
    g = lines["IRS-G (proposed)"]
    assert list(g.get_xdata()) == [1, 2, 3] and list(g.get_ydata()) == [1.22, 0.83, 0.71]
    assert list(lines["IRS-M (proposed)"].get_xdata()) == [1, 3]         # the failed point left out ...
    assert sum(list(ln.get_xdata()) == [2.0, 2.0] for ln in left.get_lines()) == 1     # ... and marked
    # the static brackets: one segment per point from the lower bound to the found value, schemes side by side
    segments = [s for c in right.collections for s in c.get_segments()]
    assert len(segments) == 8
    assert all(np.allclose(s[:, 1], [0.01, 0.02]) for s in segments)     # minus the per-slot worst rate
    assert any(np.allclose(s[:, 0], 1.0 - 0.12) for s in segments)
    marks = [ln for ln in right.get_lines() if len(ln.get_xdata()) == 1]
    assert sorted(ln.get_markerfacecolor() == "white" for ln in marks).count(True) == 5       # K = 2, 3 open
    table = static_table(summary)
    assert list(table.columns[-2:]) == ["width_bps_hz", "certify_converged"]
    assert np.allclose(table["width_bps_hz"], 0.01)
    plt.close(fig)
