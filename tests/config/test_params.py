import numpy as np
import pytest

from irs_lib.config.loading import load_params
from irs_lib.config.resolve import resolve
from irs_lib.core.errors import ConfigError
from tests.conftest import PARAMS


def test_paper_profile_resolves_the_derived_quantities(paper):
    params, s = paper
    assert s.n_slots == 100
    assert np.isclose(s.d_max_m, 30.0)
    assert np.isclose(s.p_avg_w, 1.0) and np.isclose(s.p_max_w, 1.5, rtol=1e-3)
    assert np.isclose(10 * np.log10(s.noise_w) + 30, -109.0)
    assert np.isclose(s.element_spacing_m, s.wavelength_m / 2)
    assert s.n_elements == 100
    # every value the paper leaves open is named with a reason
    for key in ("mobility.flight_time_s", "radio.bandwidth_hz", "radio.wavelength_m",
                "radio.element_spacing_wavelengths", "scenario.irs.lx", "design.n_randomisations",
                "design.initial_trajectory", "design.seed", "evaluation.jammer_irs_min_distance_m"):
        assert params.assumptions.get(key, "").strip(), key


def test_resolved_dict_has_exactly_the_documented_keys(paper):
    _, s = paper
    keys = {"gn_m", "jammer_center_m", "jammer_radius_m", "irs_m", "irs_lx", "irs_lz", "wavelength_m",
            "element_spacing_m", "rho", "noise_w", "jammer_power_w", "p_avg_w", "p_max_w", "v_max_mps", "dt_s",
            "n_slots", "q_start_m", "q_end_m", "uav_height_m", "jammer_irs_min_distance_m", "cascade_convention",
            "channel_model", "jammer_exclusion"}
    assert set(s.resolved_dict()) == keys


def test_smoke_extends_paper():
    p = load_params(PARAMS / "smoke.yaml")
    assert p.name == "smoke" and p.scenario.irs.lx == 2 and p.radio.p_avg_dbm == 30.0


def test_base_takes_the_place_of_the_chains_root():
    """--base replaces paper.yaml at the root of the chain: an ablation that extends a figure's file keeps
    that figure's sweep axis and its own overrides on the smoke profile."""
    p = load_params(PARAMS / "ablation_maxmin_pm.yaml", base=PARAMS / "smoke.yaml")
    fig3 = load_params(PARAMS / "fig3.yaml")
    assert p.scenario.irs.lx == 2 and p.mobility.flight_time_s == 10.0                 # smoke's
    assert p.sweep.jammer_power_dbm == fig3.sweep.jammer_power_dbm                     # fig3's axis
    assert p.design.p2_method == "maxmin" and p.sweep.jammer_radius_m == [20.0]        # the file's own
    assert p.name == "ablation_maxmin_pm"
    fig = load_params(PARAMS / "fig3.yaml", base=PARAMS / "smoke.yaml")               # one link: as before
    assert fig.scenario.irs.lx == 2 and fig.sweep.jammer_power_dbm == fig3.sweep.jammer_power_dbm


def test_base_goes_under_a_file_that_extends_nothing(tmp_path):
    f = tmp_path / "alone.yaml"
    f.write_text("name: alone\nradio:\n  jammer_power_dbm: 12.0\n")
    p = load_params(f, base=PARAMS / "smoke.yaml")
    assert p.name == "alone" and p.radio.jammer_power_dbm == 12.0 and p.scenario.irs.lx == 2


@pytest.mark.parametrize(
    "override, field",
    [
        ("radio.bandwith_hz=1e6", "radio.bandwith_hz"),                 # misspelt key
        ("scenario.jammer_radius_m=-1", "scenario.jammer_radius_m"),    # negative radius
        ("radio.wavelength_m=0", "radio.wavelength_m"),
        ("mobility.dt_s=-0.5", "mobility.dt_s"),
        ("radio.bandwidth_hz=fast", "radio.bandwidth_hz"),              # non-numeric
        ("design.scheme=magic", "design.scheme"),
        ("design.jammer_samples=0", "design.jammer_samples"),
        ("radio.p_max_dbm=20", "p_max_dbm"),                            # p_max below p_avg
        ("scenario.irs.n_elements=99", "n_elements"),                   # L != Lx * Lz
        ("mobility.flight_time_s=5", "q_end_m"),                        # unreachable end
        ("scenario.jammer_radius_m=100", "jammer_radius_m"),            # ball reaches the UAV height
        ("design.scheme=no_irs", "scenario.irs"),                       # an IRS position for no_irs
        ("assumptions.radio.nonsense=why", "assumptions"),              # assumption naming no field
    ],
)
def test_bad_parameters_name_the_field(override, field):
    with pytest.raises(ConfigError) as exc:
        load_params(PARAMS / "paper.yaml", [override])
    assert field in str(exc.value)


def test_wrong_unit_key_is_rejected():
    with pytest.raises(ConfigError, match="radio.p_avg_w: unknown parameter"):
        load_params(PARAMS / "paper.yaml", ["radio.p_avg_w=1.0"])


def test_resolved_dict_round_trips_through_json(paper):
    """config.json's ``resolved`` object, derived from the System's fields, reads back to an equal System."""
    import json
    from dataclasses import fields

    from irs_lib.model.system import System

    _, s = paper
    back = System.from_resolved_dict(json.loads(json.dumps(s.resolved_dict())))
    for f in fields(System):
        a, b = getattr(back, f.name), getattr(s, f.name)
        assert ((a == b) if isinstance(b, str)
                else np.array_equal(np.asarray(a, dtype=float), np.asarray(b, dtype=float))), f.name
        assert type(a) is type(b), f.name
    # a config.json written before cascade_convention existed reads back with the paper's convention, one
    # written before the channel model was a scenario setting with the far-field model and its region
    old = {k: v for k, v in s.resolved_dict().items()
           if k not in ("cascade_convention", "channel_model", "jammer_exclusion")}
    back = System.from_resolved_dict(old)
    assert (back.cascade_convention, back.channel_model, back.jammer_exclusion) == ("paper", "far_field",
                                                                                     "reference_element")


def test_no_irs_system_round_trips(paper):
    from irs_lib.model.system import System

    _, s = system_for_no_irs()
    back = System.from_resolved_dict(s.resolved_dict())
    assert back.irs_m is None and back.n_elements == 0


def system_for_no_irs():
    params = load_params(PARAMS / "paper.yaml", ["scenario.irs=null", "design.scheme=no_irs"])
    return params, resolve(params)


def test_a_nearly_empty_admissible_region_is_rejected_up_front(monkeypatch):
    """An exclusion ball that leaves too little of the hemisphere is refused by the schema, naming the field.

    With an IRS 60 m above the centre and a 60 m exclusion radius about 13 % of the hemisphere stays
    admissible; with the threshold raised to 20 % the schema must refuse it (and accept it at 1 %).
    """
    import irs_lib.config.schema as schema

    overrides = ["scenario.irs.position_m=[250, 50, 60.01]", "evaluation.jammer_irs_min_distance_m=60"]
    load_params(PARAMS / "paper.yaml", overrides)
    monkeypatch.setattr(schema, "MIN_ADMISSIBLE_SHARE", 0.2)
    with pytest.raises(ConfigError, match="jammer_irs_min_distance_m.*admissible"):
        load_params(PARAMS / "paper.yaml", overrides)


def test_sampling_a_nearly_empty_region_raises_a_region_error():
    from irs_lib.core.errors import IrsLibError, RegionError
    from irs_lib.model.jammer import JammerRegion

    region = JammerRegion(np.zeros(3), 20.0, np.array([0.0, 0.0, 1e4 + 0.01]), 1e4)   # admissible: a sliver of the base
    with pytest.raises(RegionError, match="jammer_irs_min_distance_m") as err:
        region.sample_volume(100, np.random.default_rng(0))
    assert isinstance(err.value, IrsLibError)


def test_an_irs_on_the_gn_is_rejected():
    with pytest.raises(ConfigError, match="scenario.irs.position_m.*wavelength"):
        load_params(PARAMS / "paper.yaml", ["scenario.irs.position_m=[200, 100, 0.1]"])


def test_the_channel_model_sets_its_admissible_region():
    """scenario.channel_model resolves into System.channel_model with its own region unless
    evaluation.jammer_exclusion says otherwise; the paper profile keeps the far-field model and region."""
    far = resolve(load_params(PARAMS / "paper.yaml"))
    assert (far.channel_model, far.jammer_exclusion) == ("far_field", "reference_element")
    exact = resolve(load_params(PARAMS / "paper.yaml", ["scenario.channel_model=exact"]))
    assert (exact.channel_model, exact.jammer_exclusion) == ("exact", "every_element")
    both = resolve(load_params(PARAMS / "paper.yaml", ["evaluation.jammer_exclusion=every_element"]))
    assert (both.channel_model, both.jammer_exclusion) == ("far_field", "every_element")


@pytest.mark.parametrize("overrides, field", [
    (["scenario.channel_model=spherical"], "scenario.channel_model"),
    (["scenario.channel_model=exact", "evaluation.jammer_exclusion=reference_element"], "evaluation.jammer_exclusion"),
    (["evaluation.jammer_exclusion=everywhere"], "evaluation.jammer_exclusion"),
    (["evaluation.channel_model=exact"], "scenario.channel_model"),
    (["design.warm_start=far_field"], "design.warm_start"),                   # a warm start needs the exact model
    (["scenario.channel_model=exact", "design.warm_start=exact"], "design.warm_start"),
])
def test_a_bad_channel_model_or_region_names_the_field(overrides, field):
    with pytest.raises(ConfigError) as exc:
        load_params(PARAMS / "paper.yaml", overrides)
    assert field in str(exc.value)


def test_a_config_written_with_the_evaluator_channel_model_reads_back():
    """config.json files written while the channel model was evaluation.channel_model (always far_field for
    a design) validate, with the far-field model."""
    from irs_lib.config.loading import params_from_dict

    d = load_params(PARAMS / "paper.yaml").model_dump(mode="json")
    del d["scenario"]["channel_model"]
    del d["evaluation"]["jammer_exclusion"]
    d["evaluation"]["channel_model"] = "far_field"
    back = params_from_dict(d)
    assert back.scenario.channel_model == "far_field" and back.evaluation.jammer_exclusion is None


def test_the_exact_region_keeps_the_nominal_centre_admissible():
    """Under every_element the nominal centre must be r_min from every element: IRS-M (5.10 m from the
    centre) with r_min = 5 passes the reference-element check but a far element is nearer than 5 m."""
    irs_m = ["scenario.irs.position_m=[251, 50, 5]", "evaluation.jammer_irs_min_distance_m=5"]
    load_params(PARAMS / "paper.yaml", irs_m)
    with pytest.raises(ConfigError, match="centre must be admissible"):
        load_params(PARAMS / "paper.yaml", irs_m + ["scenario.channel_model=exact"])
