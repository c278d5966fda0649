"""The robustness figure: in the panel of worst cases against the admissible jammer-IRS distance, no two legend
entries look alike (a deployment's proposed and non-robust designs share its colour)."""

import matplotlib.pyplot as plt
import pandas as pd

from irs_lib.analysis.vocabulary import SHORT_RATE
from irs_lib.figures.robustness import robustness_panels

LABELS = ["proposed@irs_g", "proposed@irs_m", "no_irs", "non_robust@irs_g", "non_robust@irs_m"]


def test_every_line_of_the_distance_panel_has_its_own_look():
    summary = pd.DataFrame([{"label": lbl, "status": "ok", "jammer_radius_m": 20.0,
                             **{m: 1.0 + 0.1 * i for m in SHORT_RATE}} for i, lbl in enumerate(LABELS)])
    distance = pd.DataFrame([{"label": lbl, "min_irs_distance_m": d, "rate_per_slot_worst_bps_hz": 1.0 + d,
                              "rate_static_worst_bps_hz": 1.1 + d} for lbl in LABELS for d in (0.25, 1.0, 5.0)])
    fig = robustness_panels(summary, distance)
    handles, names = fig.axes[1].get_legend_handles_labels()
    assert len(names) == 8                      # two lines of each proposed and non-robust design; none for no_irs
    looks = {(h.get_color(), h.get_linestyle(), h.get_marker(), str(h.get_markerfacecolor())) for h in handles}
    assert len(looks) == len(handles), names
    plt.close(fig)
