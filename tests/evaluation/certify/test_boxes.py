"""Boxes (irs_lib.evaluation.certify.boxes): the initial partition tiles the bounding box exactly, the octant
split tiles its parent, and the region test and the projection do what they say."""

from __future__ import annotations

import numpy as np
import pytest

from irs_lib.evaluation.certify.boxes import initial_boxes, meets_region, project_admissible, split_octants
from irs_lib.model.jammer import JammerRegion
from tests.conftest import IRS_M
from tests.evaluation.certify.cases import region_excess_m


@pytest.mark.parametrize("centre, radius", [((250.3, 50.1, 0.0), 17.3), ((250.0, 50.0, 0.0), 20.0),
                                            ((-3.7, 1e3 / 3, 0.1), 0.7)])
def test_initial_boxes_tile_the_bounding_box_exactly(centre, radius):
    """Each shared face has equal coordinates on both sides, and the outer faces are the bounding box's
    (c = (250.3, 50.1, 0), R = 17.3 left 64 gaps of up to 2.8e-14 m when hi was lo + side)."""
    c = np.array(centre)
    lo, hi = initial_boxes(JammerRegion(c, radius, None, 0.0))
    lo, hi = lo.reshape(8, 8, 4, 3), hi.reshape(8, 8, 4, 3)
    assert np.array_equal(lo[1:, :, :, 0], hi[:-1, :, :, 0])
    assert np.array_equal(lo[:, 1:, :, 1], hi[:, :-1, :, 1])
    assert np.array_equal(lo[:, :, 1:, 2], hi[:, :, :-1, 2])
    assert np.all(lo[0, :, :, 0] == c[0] - radius) and np.all(hi[-1, :, :, 0] == c[0] + radius)
    assert np.all(lo[:, 0, :, 1] == c[1] - radius) and np.all(hi[:, -1, :, 1] == c[1] + radius)
    assert np.all(lo[:, :, 0, 2] == c[2]) and np.all(hi[:, :, -1, 2] == c[2] + radius)
    # the other two coordinates of a face are those of its neighbour too
    assert np.array_equal(lo[1:, :, :, 1:], lo[:-1, :, :, 1:]) and np.array_equal(hi[1:, :, :, 1:], hi[:-1, :, :, 1:])
    np.testing.assert_allclose(hi - lo, radius / 4, rtol=1e-12)


def test_octants_tile_their_parent(rng):
    lo = rng.uniform(-5, 5, (6, 3))
    hi = lo + rng.uniform(1e-3, 2, (6, 3))
    lo_c, hi_c, parent = split_octants(lo, hi)
    assert np.array_equal(parent, np.repeat(np.arange(6), 8))
    np.testing.assert_allclose(np.prod(hi_c - lo_c, axis=1).reshape(6, 8).sum(axis=1), np.prod(hi - lo, axis=1),
                               rtol=1e-12)
    assert np.all(lo_c >= lo[parent]) and np.all(hi_c <= hi[parent])
    mid = 0.5 * (lo + hi)
    assert np.all((lo_c == lo[parent]) | (lo_c == mid[parent])) and np.all((hi_c == hi[parent]) | (hi_c == mid[parent]))


def test_meets_region_drops_only_boxes_that_miss_it():
    region = JammerRegion(np.array([250.0, 50.0, 0.0]), 20.0, np.array(IRS_M), 2.0)
    c, irs = region.center_m, region.irs_m
    lo = np.array([c + [25, 0, 0], c + [14, 14, 0], irs - 0.5, irs - 2.0])
    ok = meets_region(region, lo, lo + 1.0)
    # beyond the radius; reaching inside it; inside the exclusion ball; straddling its sphere
    assert ok.tolist() == [False, True, False, True]


def test_projection_is_admissible_and_keeps_admissible_points(rng):
    region = JammerRegion(np.array([250.0, 50.0, 0.0]), 20.0, np.array(IRS_M), 2.0)
    pts = region.center_m + rng.normal(size=(500, 3)) * 15
    proj, ok = project_admissible(region, pts)
    assert ok.mean() > 0.95 and np.all(region.admissible(proj[ok]))
    inside = region.admissible(pts)
    np.testing.assert_allclose(proj[inside], pts[inside], rtol=0, atol=4 * np.spacing(300.0))   # c + (x - c) rounds


def test_projected_points_satisfy_the_constraints_exactly(rng):
    """Points beyond the cap, below the base and inside the exclusion ball (IRS-M, rho_0 = 2 m) project onto
    points that satisfy every constraint with no tolerance."""
    region = JammerRegion(np.array([250.3, 50.1, 0.0]), 17.3, np.array(IRS_M), 2.0)
    dirs = rng.normal(size=(3000, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    pts = np.concatenate([region.center_m + dirs * rng.uniform(17.3, 30.0, (3000, 1)),
                          region.irs_m + dirs * rng.uniform(0.0, 2.0, (3000, 1)),
                          region.center_m + dirs * 17.3, region.irs_m + dirs * 2.0])
    y, ok = project_admissible(region, pts)
    assert ok.mean() > 0.9
    assert np.all(region_excess_m(region, y[ok]) <= 0.0)
    inside = region.sample_volume(500, rng)                      # already in the region: left as they are
    inside = inside[region_excess_m(region, inside) <= 0.0]
    assert np.array_equal(project_admissible(region, inside)[0], inside)
