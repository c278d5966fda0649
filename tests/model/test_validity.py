"""The far-field validity indicators: the Fraunhofer distance of the array and the exact phase error of
the first-order expansion of eq. (7)-(8) for each link."""

from dataclasses import replace

import numpy as np

from irs_lib.model.channel_model import with_channel_model
from irs_lib.model.channels import irs_channel
from irs_lib.model.exact import element_positions, exact_irs_channel
from irs_lib.model.validity import (
    aperture_diagonal_m,
    far_field_validity,
    first_order_phase_error_rad,
    fraunhofer_distance_m,
    validity_warning,
)
from tests.conftest import IRS_M, system_for


def test_the_fraunhofer_distance_of_the_paper_array(paper):
    """10 x 10 at lambda / 2: the diagonal of the element centres is 9 sqrt(2) d = 2.53 m, d_F = 32.2 m."""
    _, s = paper
    pos = element_positions(s)
    diag = np.max(np.linalg.norm(pos[:, None] - pos[None], axis=-1))
    assert np.isclose(aperture_diagonal_m(s), diag, rtol=1e-12)
    assert np.isclose(fraunhofer_distance_m(s), 2 * diag**2 / s.wavelength_m, rtol=1e-12)
    assert 32.1 < fraunhofer_distance_m(s) < 32.3


def test_the_phase_error_is_the_channels_own_and_falls_like_one_over_distance(paper, rng):
    """Far from the array (errors below pi) the indicator is the largest phase of h_exact / h_far_field over
    the elements, computed from the two channels independently; it falls tenfold per decade of distance."""
    _, s = paper
    for _ in range(5):
        direction = rng.normal(size=3)
        direction[2] = abs(direction[2])
        node = s.irs_m + 300.0 * direction / np.linalg.norm(direction)
        err = first_order_phase_error_rad(s, node)
        assert err < np.pi
        wrapped = np.max(np.abs(np.angle(exact_irs_channel(node, s) / irs_channel(node, s))))
        assert np.isclose(err, wrapped, rtol=1e-9, atol=1e-12)
        far = first_order_phase_error_rad(s, s.irs_m + 10.0 * (node - s.irs_m))
        assert 9.0 < err / far < 11.0


def test_the_links_of_a_design(paper):
    """IRS-G: the GN 5.10 m from the array, inside d_F, with a phase error of several radians; the jammer
    centre and the UAV outside. The UAV link is taken at its closest slot."""
    _, s = paper
    uav = np.array([[0.0, 0.0, 100.0], [200.0, 100.0, 100.0], [400.0, 200.0, 100.0]])
    v = far_field_validity(s, uav)
    gn, jam, up = (v["links"][k] for k in ("gn_irs", "jammer_center_irs", "uav_irs_closest"))
    assert np.isclose(gn["distance_m"], np.linalg.norm(s.gn_m - s.irs_m)) and gn["inside_fraunhofer"]
    assert gn["max_phase_error_rad"] > np.pi and np.isclose(gn["distance_over_fraunhofer"],
                                                             gn["distance_m"] / v["fraunhofer_distance_m"])
    assert not jam["inside_fraunhofer"] and not up["inside_fraunhofer"]
    assert up["slot"] == 1 and np.isclose(up["distance_m"], np.linalg.norm(uav[1] - s.irs_m))
    assert up["max_phase_error_rad"] < gn["max_phase_error_rad"]
    assert far_field_validity(replace(s, irs_m=None, irs_lx=0, irs_lz=0), uav) is None


def test_solve_warns_in_one_line_for_a_far_field_design_in_the_near_field(paper):
    _, s = paper
    uav = np.array([[200.0, 100.0, 100.0]])
    line = validity_warning(s, far_field_validity(s, uav))
    assert line is not None and "\n" not in line and "GN-IRS 5.10 m" in line and "32.2 m" in line
    assert "jammer" not in line
    _, m = system_for("paper.yaml", f"scenario.irs.position_m={IRS_M}")
    assert "jammer centre-IRS 5.10 m" in validity_warning(m, far_field_validity(m, uav))
    # an exact design has no warning; nor has a far-field design with every link outside d_F
    assert validity_warning(with_channel_model(s, "exact"), far_field_validity(s, uav)) is None
    far = replace(s, gn_m=np.array([150.0, 100.0, 0.0]))                  # 51 m from IRS-G
    assert not far_field_validity(far, uav)["links"]["gn_irs"]["inside_fraunhofer"]
    assert validity_warning(far, far_field_validity(far, uav)) is None


def test_a_single_element_has_no_fraunhofer_distance_and_every_link_is_outside_it():
    from tests.conftest import system_for
    _, system = system_for("smoke.yaml", "scenario.irs.lx=1", "scenario.irs.lz=1")
    uav = np.array([[100.0, 100.0, 100.0], [200.0, 100.0, 100.0]])
    v = far_field_validity(system, uav)
    assert v["fraunhofer_distance_m"] == 0.0
    assert all(link["distance_over_fraunhofer"] is None and not link["inside_fraunhofer"]
               for link in v["links"].values())
