"""The claims-map figure: one coloured cell per claim and regime point."""

import pytest

from irs_lib.analysis.claims_map import claims_map, point_verdicts
from irs_lib.figures.claims_map import plot_claims_map
from tests.helpers.claims_tables import fig3_base, fig3_summary


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_figure_has_one_cell_per_point():
    cmap = claims_map(fig3_summary(fig3_base(), bound_gap=0.05))
    fig = plot_claims_map(cmap)
    ax = fig.axes[0]
    assert len(ax.patches) == len(point_verdicts(cmap))
    assert len(ax.get_yticklabels()) == 5      # 3a, 3b, 3c, 3d, 3e
