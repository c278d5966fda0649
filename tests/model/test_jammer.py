import numpy as np
import pytest
from scipy import stats

from irs_lib.model.jammer import ADMISSIBLE_TOL_M, JammerRegion, design_samples
from tests.conftest import IRS_M, system_for


def _region(radius=20.0, irs=None, rmin=0.0):
    return JammerRegion(np.array([250.0, 50.0, 0.0]), radius, None if irs is None else np.asarray(irs, float), rmin)


def test_volume_samples_are_uniform_in_volume():
    reg = _region()
    pts = reg.sample_volume(20000, np.random.default_rng(3), include_center=False)
    rel = pts - reg.center_m
    r = np.linalg.norm(rel, axis=1)
    assert np.all(r <= 20.0 + 1e-9) and np.all(rel[:, 2] >= 0)
    # uniform in volume: (r/R)^3 ~ U(0,1), cos(polar) ~ U(0,1), azimuth ~ U(0, 2 pi)
    for u in ((r / 20.0) ** 3, rel[:, 2] / r, (np.arctan2(rel[:, 1], rel[:, 0]) % (2 * np.pi)) / (2 * np.pi)):
        assert stats.kstest(u, "uniform").pvalue > 1e-3
    # a Kolmogorov-Smirnov test that can fail: the radius itself is not uniform
    assert stats.kstest(r / 20.0, "uniform").pvalue < 1e-6


def test_sampling_is_deterministic_and_includes_the_centre():
    reg = _region()
    a = reg.sample_volume(50, np.random.default_rng(1))
    b = reg.sample_volume(50, np.random.default_rng(1))
    assert np.array_equal(a, b) and np.array_equal(a[0], reg.center_m)
    assert not np.array_equal(a, reg.sample_volume(50, np.random.default_rng(2)))
    _, s = system_for("paper.yaml")
    assert np.array_equal(design_samples(s, 10, 5), design_samples(s, 10, 5))


def test_exclusion_ball_around_the_irs_is_respected():
    reg = _region(irs=IRS_M, rmin=2.0)
    rng = np.random.default_rng(0)
    for pts in (reg.sample_volume(3000, rng), reg.sample_cap(500, rng), reg.sample_base(500, rng)):
        assert np.all(np.linalg.norm(pts - reg.irs_m, axis=1) >= 2.0 - 1e-9)
        assert np.all(reg.admissible(pts))
    sph = reg.sample_exclusion_sphere(200, rng)
    assert len(sph) > 0 and np.allclose(np.linalg.norm(sph - reg.irs_m, axis=1), 2.0)
    assert reg.closest_irs_distance_m() == pytest.approx(2.0)


def test_surfaces_lie_on_their_surfaces():
    reg = _region()
    rng = np.random.default_rng(0)
    assert np.allclose(np.linalg.norm(reg.sample_cap(100, rng) - reg.center_m, axis=1), 20.0)
    base = reg.sample_base(100, rng)
    assert np.allclose(base[:, 2], 0.0) and np.all(np.linalg.norm(base - reg.center_m, axis=1) <= 20.0)


def test_projection_lands_in_the_hemisphere(rng):
    reg = _region()
    pts = reg.center_m + rng.normal(size=(500, 3)) * 30
    proj = reg.project_to_hemisphere(pts)
    assert np.all(reg.in_hemisphere(proj))
    inside = reg.in_hemisphere(pts)
    assert np.allclose(proj[inside], pts[inside])


def test_zero_radius_is_the_centre():
    reg = _region(radius=0.0)
    pts = reg.sample_volume(5, np.random.default_rng(0))
    assert np.allclose(pts, reg.center_m)
    _, s = system_for("paper.yaml", "scenario.jammer_radius_m=0")
    assert np.array_equal(design_samples(s, 1000, 1), s.jammer_center_m[None, :])


def test_admissibility_has_one_tolerance():
    """A point beyond the cap, below the base or inside the exclusion ball by half the tolerance is admissible;
    by twice the tolerance it is refused (and so are exclusion-sphere samples outside the hemisphere)."""
    reg = _region(irs=IRS_M, rmin=2.0)
    c, r = reg.center_m, reg.irs_m
    up = np.array([0.6, 0.0, 0.8])                      # a cap direction away from the IRS
    for k, ok in ((0.5, True), (2.0, False)):
        d = k * ADMISSIBLE_TOL_M
        cap = c + (20.0 + d) * up
        base = c + np.array([3.0, -4.0, -d])
        ball = r + (2.0 - d) * np.array([0.0, 1.0, 0.0])
        assert reg.admissible(np.stack([cap, base, ball])).tolist() == [ok] * 3
        assert reg.in_hemisphere(np.stack([cap, base])).tolist() == [ok] * 2
    sph = reg.sample_exclusion_sphere(500, np.random.default_rng(4))
    rel = sph - c
    assert np.all(np.linalg.norm(rel, axis=1) <= 20.0 + ADMISSIBLE_TOL_M) and np.all(rel[:, 2] >= -ADMISSIBLE_TOL_M)
