"""The b-bit phases' figure: per D_m a panel of rates versus b (continuous at the right end) and one of each
curve minus its deployment's continuous design; w/o IRS a horizontal line; a failed point marked at its b."""

import matplotlib.pyplot as plt
import numpy as np

from irs_lib.figures.phase_bits import bits_positions, rate_vs_bits
from tests.helpers.claims_tables import phase_bits_summary


def test_every_curve_and_the_loss_below_it():
    summary = phase_bits_summary()
    assert bits_positions(summary) == {1.0: 1.0, 2.0: 2.0, 3.0: 3.0, None: 4.0}
    summary.loc[(summary["point"] == "quantised-irs_m_D20_b2"), "status"] = "failed"
    fig = rate_vs_bits(summary)
    top0, top20, low0, low20 = fig.axes
    assert [t.get_text() for t in low0.get_xticklabels()] == ["1", "2", "3", "continuous"]
    lines = {ln.get_label(): ln for ln in top0.get_lines()}
    g = lines["IRS-G, designed for b bits"]
    assert list(g.get_xdata()) == [1.0, 2.0, 3.0, 4.0] and list(g.get_ydata()) == [3.0, 3.3, 3.38, 3.4]
    assert list(lines["IRS-G, continuous design rounded"].get_xdata()) == [1.0, 2.0, 3.0]
    assert list(lines["w/o IRS"].get_ydata()) == [2.0, 2.0]
    loss = {ln.get_label(): ln for ln in low0.get_lines()}
    assert np.allclose(loss["IRS-G, continuous design rounded"].get_ydata(), [-0.5, -0.15, -0.03])
    # the failed point: left out of its curve, marked by a vertical line at b = 2 in both panels of D_m = 20
    q = {ln.get_label(): ln for ln in top20.get_lines()}["IRS-M, continuous design rounded"]
    assert list(q.get_xdata()) == [1.0, 3.0]
    assert sum(list(ln.get_xdata()) == [2.0, 2.0] for ln in low20.get_lines()) == 1
    plt.close(fig)
