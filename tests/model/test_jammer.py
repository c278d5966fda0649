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


def test_the_exact_region_keeps_every_admissible_point_r_min_from_every_element():
    """Property test: under the exact model (every_element) every admissible point and every sample of every
    sampler lies at least r_min from every element (within the one tolerance); the far-field region of the
    same system admits points within r_min of a far element (IRS-M, 4 x 4), and is the reference ball."""
    from irs_lib.model.channel_model import with_channel_model
    from irs_lib.model.exact import element_positions

    _, far = system_for("paper.yaml", f"scenario.irs.position_m={IRS_M}", "scenario.irs.lx=4", "scenario.irs.lz=4")
    exact = with_channel_model(far, "exact")
    assert exact.jammer_exclusion == "every_element"
    elements, r_min = element_positions(exact), exact.jammer_irs_min_distance_m
    reg, reg_far = JammerRegion.from_system(exact), JammerRegion.from_system(far)
    assert not reg_far.every_element and np.array_equal(reg_far.centers_m, far.irs_m[None, :])
    rng = np.random.default_rng(4)
    for trial in range(20):                      # random points about the array and the hemisphere
        pts = far.irs_m + rng.normal(scale=rng.uniform(0.5, 15.0), size=(2000, 3))
        ok = reg.admissible(pts)
        d = np.linalg.norm(pts[:, None, :] - elements[None], axis=-1).min(axis=1)
        assert np.all(d[ok] >= r_min - ADMISSIBLE_TOL_M)
        assert np.all(ok == (reg_far.in_hemisphere(pts) & (d >= r_min - ADMISSIBLE_TOL_M)))
    near_far_element = reg_far.admissible(pts) & (np.linalg.norm(pts[:, None, :] - elements[None], axis=-1).min(axis=1)
                                                  < r_min - 1e-6)
    assert near_far_element.any()
    for sample in (reg.sample_volume(3000, rng), reg.sample_cap(500, rng), reg.sample_base(500, rng),
                   reg.sample_exclusion_sphere(500, rng), design_samples(exact, 500, 3)):
        assert len(sample) > 0
        d = np.linalg.norm(sample[:, None, :] - elements[None], axis=-1).min(axis=1)
        assert np.all(d >= r_min - ADMISSIBLE_TOL_M) and np.all(reg.admissible(sample))
    sph = reg.sample_exclusion_sphere(500, rng)              # on the boundary of the union of the balls
    assert np.allclose(np.linalg.norm(sph[:, None, :] - elements[None], axis=-1).min(axis=1), r_min)
    assert reg.closest_irs_distance_m() == pytest.approx(r_min)


def test_the_far_field_region_of_the_paper_profile_is_unchanged():
    """The paper profile's region is the one ball about q_r: admissibility and every sampler give the bytes
    of a region built without exclusion centres."""
    _, s = system_for("paper.yaml", f"scenario.irs.position_m={IRS_M}")
    reg = JammerRegion.from_system(s)
    old = JammerRegion(s.jammer_center_m, s.jammer_radius_m, s.irs_m, s.jammer_irs_min_distance_m)
    assert not reg.every_element
    for name in ("sample_volume", "sample_cap", "sample_base", "sample_exclusion_sphere"):
        a = getattr(reg, name)(300, np.random.default_rng(9))
        b = getattr(old, name)(300, np.random.default_rng(9))
        assert np.array_equal(a, b), name
    pts = s.irs_m + np.random.default_rng(1).normal(scale=5.0, size=(1000, 3))
    assert np.array_equal(reg.admissible(pts), old.admissible(pts))


def test_same_admissible_region_knows_the_exact_models_balls():
    """A region of one ball about q_r is the system's own under every_element only where no ball reaches the
    hemisphere: IRS-M (inside it) no, IRS-G (50 m from it) yes; the far-field system with its own radius yes."""
    from irs_lib.model.channel_model import with_channel_model
    from irs_lib.model.jammer import same_admissible_region

    for irs, inside in ((IRS_M, True), ([201.0, 100.0, 5.0], False)):
        _, far = system_for("paper.yaml", f"scenario.irs.position_m={irs}")
        exact = with_channel_model(far, "exact")
        assert same_admissible_region(far, far.jammer_irs_min_distance_m)
        assert same_admissible_region(exact, exact.jammer_irs_min_distance_m) is not inside


def test_the_exact_regions_shortcut_for_far_points_gives_the_full_tests_answer():
    """admissible under every_element skips the L element distances for points well clear of the array's
    bounding ball: on points on and about the balls (within 1e-9 m of r_min), about the shortcut's own threshold
    and spread over the hemisphere, and for a single point and a (..., 10, 3) batch, its answer is the full test's
    (the nearest element's distance against r_min - ADMISSIBLE_TOL_M)."""
    from irs_lib.model.channel_model import with_channel_model
    from irs_lib.model.jammer import FAR_MARGIN_M

    _, far = system_for("paper.yaml", f"scenario.irs.position_m={IRS_M}", "scenario.irs.lx=4", "scenario.irs.lz=4")
    reg = JammerRegion.from_system(with_channel_model(far, "exact"))
    centres, r_min = reg.exclusion_centers_m, reg.min_irs_distance_m
    rng = np.random.default_rng(11)
    u = rng.standard_normal((6000, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    on_balls = centres[rng.integers(0, len(centres), 3000)] + u[:3000] * (
        r_min + rng.choice([-1e-9, -1e-10, 0.0, 1e-10, 1e-9, 0.3], 3000))[:, None]
    middle = 0.5 * (centres.min(axis=0) + centres.max(axis=0))
    reach = np.max(np.linalg.norm(centres - middle, axis=1))
    at_threshold = middle + u[3000:] * (reach + r_min + rng.choice([-FAR_MARGIN_M, 0.0, FAR_MARGIN_M, 1e-3],
                                                                   3000))[:, None]
    spread = reg.sample_volume(3000, rng)
    pts = np.concatenate([on_balls, at_threshold, spread]).reshape(-1, 10, 3)
    full = reg.in_hemisphere(pts) & (reg.exclusion_distance_m(pts) >= r_min - ADMISSIBLE_TOL_M)
    got = reg.admissible(pts)
    assert got.shape == (900, 10) and np.array_equal(got, full)
    assert 0 < full.sum() < full.size                          # both answers occur
    assert reg.admissible(pts[0, 0]).shape == () and bool(reg.admissible(pts[0, 0])) == bool(full[0, 0])
