"""The typed parameter schema: what a parameter file may contain, with units and allowed ranges.

A parameter file (``params/*.yaml``) is validated by :class:`Params`: unknown keys are rejected,
every field has its unit in its name and its allowed range here. Loading (``extends``, ``--set``) is
:mod:`irs_lib.config.loading`; the derived SI quantities are :func:`irs_lib.config.resolve.resolve`.

The ``assumptions`` mapping names each value the paper leaves open (a dotted field path) with the
reason for the choice; the validator checks that every path names a real field, and the report
prints the table.

Scheme names: the built-in schemes are :data:`SCHEMES`; a scheme added with
:func:`irs_lib.design.schemes.register_scheme` is accepted too (:func:`accept_scheme`). P2 methods:
:data:`irs_lib.solvers.phases.methods.P2_METHODS`, the one list.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from irs_lib.model.channel_model import CHANNEL_MODEL_NAMES, default_exclusion
from irs_lib.model.exact import element_offsets_m
from irs_lib.model.gains import CASCADE_CONVENTIONS
from irs_lib.model.jammer import JAMMER_EXCLUSIONS, admissible_fraction
from irs_lib.solvers.phases.methods import DISCRETE_P2_METHODS, MAX_PHASE_BITS, MIN_PHASE_BITS, P2_METHODS

MIN_ADMISSIBLE_SHARE = 0.01   # the samplers need a region that is not (nearly) empty

FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegativeFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Vec3 = tuple[FiniteFloat, FiniteFloat, FiniteFloat]

SCHEMES = ("proposed", "no_irs", "non_robust", "straight_line", "random_phases", "quantised")
_EXTRA_SCHEMES: list[str] = []       # names added by irs_lib.design.schemes.register_scheme


def accept_scheme(name: str) -> None:
    """Let the schema accept a scheme name registered outside the built-in list."""
    if name not in SCHEMES and name not in _EXTRA_SCHEMES:
        _EXTRA_SCHEMES.append(name)


def known_schemes() -> tuple[str, ...]:
    """Every scheme name the schema accepts: the built-in ones, then the registered ones."""
    return SCHEMES + tuple(_EXTRA_SCHEMES)


def _check_scheme(name: str, where: str) -> str:
    if name not in known_schemes():
        raise ValueError(f"{where}: unknown scheme {name!r}; allowed: {', '.join(known_schemes())}")
    return name


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


class IrsParams(_Strict):
    """The IRS: a uniform planar array in the x-z plane (eq. 7-8)."""

    position_m: Vec3 = Field(description="IRS reference element position (x, y, z), metres")
    lx: int = Field(ge=1, le=64, description="elements along x")
    lz: int = Field(ge=1, le=64, description="elements along z")
    n_elements: int | None = Field(default=None, ge=1, description="L; if given must equal lx*lz")

    @model_validator(mode="after")
    def _l_matches(self):
        if self.n_elements is not None and self.n_elements != self.lx * self.lz:
            raise ValueError(
                f"n_elements = {self.n_elements} but lx * lz = {self.lx} * {self.lz} = {self.lx * self.lz}; "
                "L must equal Lx * Lz"
            )
        return self


MAX_JAMMERS = 8


class JammerParams(_Strict):
    """One jammer of ``scenario.jammers``: its uncertainty hemisphere and its power."""

    center_m: Vec3 = Field(description="centre of this jammer's uncertainty hemisphere (x, y, z), metres")
    radius_m: NonNegativeFloat = Field(le=1e4, description="hemisphere radius D_k, metres (0: location known)")
    power_dbm: FiniteFloat = Field(ge=-150, le=80, description="this jammer's power p_k, dBm")


class ScenarioParams(_Strict):
    """Geometry of section II and IV."""

    q_start_m: Vec3 = Field(description="UAV start q0 (x, y, z), metres")
    q_end_m: Vec3 = Field(description="UAV end qN (x, y, z), metres")
    uav_height_m: PositiveFloat = Field(description="fixed flight height H_u, metres")
    gn_m: Vec3 = Field(description="ground node q_g, metres")
    jammer_center_m: Vec3 = Field(description="centre of the jammer's uncertainty hemisphere, metres")
    jammer_radius_m: NonNegativeFloat = Field(description="hemisphere radius D_m, metres (0: location known)")
    irs: IrsParams | None = Field(default=None, description="the IRS, or null for schemes without one")
    jammers: list[JammerParams] | None = Field(
        default=None, min_length=1, max_length=MAX_JAMMERS,
        description=f"K = 1..{MAX_JAMMERS} jammers, each {{center_m, radius_m, power_dbm}}, all transmitting at once "
                    "(the interference is their sum); null: the one jammer of jammer_center_m, jammer_radius_m and "
                    "radio.jammer_power_dbm. jammers[0] is that jammer: given both, they must agree")
    cascade_convention: Literal[CASCADE_CONVENTIONS] = Field(
        default="paper", description="reflected coefficient of element l: paper = conj(h_xr,l) h_ru,l (the printed "
                                     "h_xr^H Gamma h_ru), physical = h_xr,l h_ru,l (the two path phases add)")
    channel_model: Literal[CHANNEL_MODEL_NAMES] = Field(
        default="far_field",
        description="IRS channel of the design and of the certified evaluation: far_field (eq. 7-8, the paper's "
                    "plane wave across the array) | exact (the spherical wave: each element at its own distance, "
                    "amplitude and phase; irs_lib.model.exact)")


class RadioParams(_Strict):
    """Powers, path loss, noise and carrier."""

    p_avg_dbm: FiniteFloat = Field(ge=-60, le=60, description="GN average power p_bar, dBm")
    p_max_dbm: FiniteFloat = Field(ge=-60, le=60, description="GN peak power p_max, dBm")
    jammer_power_dbm: FiniteFloat = Field(ge=-150, le=80, description="jammer power p_m, dBm")
    rho_db: FiniteFloat = Field(ge=-100, le=0, description="path gain at the 1 m reference distance, dB")
    noise_psd_dbm_per_hz: FiniteFloat = Field(ge=-220, le=-100, description="noise PSD, dBm/Hz")
    bandwidth_hz: PositiveFloat = Field(le=1e11, description="receiver bandwidth, Hz")
    wavelength_m: PositiveFloat = Field(le=100, description="carrier wavelength lambda, metres")
    element_spacing_wavelengths: PositiveFloat = Field(le=10, description="IRS element spacing d / lambda")

    @model_validator(mode="after")
    def _peak_above_average(self):
        if self.p_max_dbm < self.p_avg_dbm:
            raise ValueError(
                f"p_max_dbm = {self.p_max_dbm} is below p_avg_dbm = {self.p_avg_dbm}; need p_max_dbm >= p_avg_dbm"
            )
        return self


class MobilityParams(_Strict):
    """Time grid and speed limit (eq. 3-4)."""

    v_max_mps: PositiveFloat = Field(le=1000, description="UAV maximum speed V_max, m/s")
    dt_s: PositiveFloat = Field(le=1000, description="slot length Delta t, seconds")
    flight_time_s: PositiveFloat = Field(le=1e5, description="flight time T_flight, seconds (N = T_flight / dt)")

    @model_validator(mode="after")
    def _integer_slots(self):
        n = self.flight_time_s / self.dt_s
        if abs(n - round(n)) > 1e-9 * max(1.0, n) or round(n) < 1:
            raise ValueError(
                f"flight_time_s / dt_s = {self.flight_time_s} / {self.dt_s} = {n:g} "
                "must be a positive integer (N slots)"
            )
        return self


class DesignParams(_Strict):
    """Choices of the design algorithm (Algorithms 1-2) and of the scheme."""

    scheme: str = Field(
        description="a scheme name: " + " | ".join(SCHEMES) + ", or one registered with register_scheme")
    p2_method: Literal[P2_METHODS] = Field(
        default="bcd", description="solver of P2.3 at fixed alpha: " + " | ".join(P2_METHODS))
    jammer_samples: int = Field(ge=1, le=100_000, description="T, sampled jammer positions in Algorithm 1")
    mu1: PositiveFloat = Field(le=1.0, description="Algorithm 1 stopping threshold, bit/s/Hz")
    mu2: PositiveFloat = Field(le=1.0, description="Algorithm 2 stopping threshold, bit/s/Hz")
    max_ao_iterations: int = Field(ge=1, le=1000, description="cap on Algorithm 2 iterations")
    max_alpha_iterations: int = Field(ge=1, le=1000, description="cap on Algorithm 1 iterations")
    max_sca_iterations: int = Field(default=3, ge=1, le=100, description="SCA steps of P3.4 per AO iteration")
    n_randomisations: int = Field(ge=0, le=100_000, description="Gaussian randomisations after the SDR")
    sdr_check_slots: int = Field(default=0, ge=0, le=100_000,
                                 description="slots per run where the SDR bound is computed")
    initial_trajectory: Literal["straight_line", "via_gn"] = Field(description="Algorithm 2's start Q^(0)")
    trust_region_m: PositiveFloat | None = Field(
        default=None, le=1e4, description="P3 step limit |q[n] - q0[n]|, metres (null: none, the paper's form)")
    min_trust_region_m: PositiveFloat = Field(
        default=0.5, le=1e4,
        description="Algorithm 2 stops when a rejected step shrinks the trust region below this, metres")
    seed: int = Field(ge=0, le=2**32 - 1, description="seed of the design's jammer samples and randomisations")
    acceptance_seed: int = Field(default=11, ge=0, le=2**32 - 1,
                                 description="seed of the design-side sampled evaluator that accepts or rejects "
                                             "Algorithm 2's steps")
    warm_start: Literal["none", "far_field"] = Field(
        default="none",
        description="none: Algorithm 2 from its initial trajectory | far_field: first the same scheme on the "
                    "far-field model, then Algorithm 2 on scenario.channel_model = exact from that design "
                    "(needs the exact model)")
    phase_bits: int | None = Field(
        default=None,
        description=f"b-bit IRS phases: null (continuous, the paper's) or b in {MIN_PHASE_BITS}..{MAX_PHASE_BITS}, "
                    "each phase in {2 pi k / 2^b}; P2.3 then solved over that alphabet (p2_method "
                    + " | ".join(DISCRETE_P2_METHODS) + "); the scheme quantised rounds the continuous design to it")

    @field_validator("scheme")
    @classmethod
    def _known_scheme(cls, value: str) -> str:
        return _check_scheme(value, "design.scheme")

    @field_validator("phase_bits", mode="before")
    @classmethod
    def _bits_in_range(cls, value):
        integral = isinstance(value, int) or (isinstance(value, float) and value.is_integer())
        if value is not None and (isinstance(value, bool) or not integral
                                  or not MIN_PHASE_BITS <= value <= MAX_PHASE_BITS):
            raise ValueError(f"design.phase_bits must be null (continuous phases) or an integer "
                             f"{MIN_PHASE_BITS}..{MAX_PHASE_BITS}")
        return value if value is None else int(value)

    @model_validator(mode="after")
    def _bits_and_method(self):
        if self.phase_bits is not None and self.p2_method not in DISCRETE_P2_METHODS:
            raise ValueError(f"design.phase_bits = {self.phase_bits} needs design.p2_method in "
                             f"{' | '.join(DISCRETE_P2_METHODS)} (got {self.p2_method!r}: no discrete counterpart)")
        if self.scheme == "quantised" and self.phase_bits is None:
            raise ValueError("design.scheme = quantised needs design.phase_bits (1..8): it rounds the continuous "
                             "design's phases to that alphabet")
        return self


class EvaluationParams(_Strict):
    """The evaluators' admissible region (docs/admissible_region.md), the certified evaluator's tolerance
    and budgets (docs/certified_worst_case.md), the Monte Carlo sample, and the design-side sampled
    search's effort (volume, surface and refinement settings; its seed is design.acceptance_seed)."""

    jammer_irs_min_distance_m: NonNegativeFloat = Field(
        le=100, description="admissible jammer-IRS distance >= this, metres")
    volume_samples: int = Field(ge=1, le=1_000_000, description="jammer positions uniform in the admissible volume")
    surface_samples: int = Field(
        ge=0, le=1_000_000,
        description="positions on each boundary surface (cap, base disc, IRS exclusion sphere)")
    mc_samples: int = Field(
        ge=1, le=1_000_000, description="independent positions for the Monte Carlo mean and 5th percentile")
    refine_candidates: int = Field(
        ge=1, le=1000, description="best candidates refined by local search, per slot and for the static case")
    refine_iterations: int = Field(ge=0, le=10_000, description="compass-search iterations of the local refinement")
    seed: int = Field(
        ge=0, le=2**32 - 1, description="seed of the reported Monte Carlo positions (independent of the design's)")
    certify_tolerance_bps_hz: PositiveFloat = Field(
        default=1e-3, le=1.0, description="bracket of every certified worst case (per slot and static), bit/s/Hz")
    certify_max_boxes_per_slot: int = Field(
        default=500_000, ge=100, le=100_000_000,
        description="branch-and-bound box budget of each slot's certified worst case")
    certify_max_boxes_static: int = Field(default=500_000, ge=100, le=100_000_000,
                                          description="branch-and-bound box budget of the certified static worst case")
    certify_max_boxes_static_product: int = Field(
        default=20_000, ge=100, le=100_000_000,
        description="box budget of the static worst case of K >= 2 jammers (product boxes, one box per jammer; "
                    "docs/certified_worst_case.md section 11); one jammer uses certify_max_boxes_static. It has no "
                    "Taylor bound and does not converge at any budget tried on the smoke profile (brackets 0.002-0.005 "
                    "bit/s/Hz after 500000 boxes, about 30 s a point; 0.005-0.009 after 20000, about 2 s), so the "
                    "default keeps it cheap: the bracket stays valid and is reported with certify_converged false")
    jammer_exclusion: Literal[JAMMER_EXCLUSIONS] | None = Field(
        default=None,
        description="where the exclusion balls of radius jammer_irs_min_distance_m sit: reference_element (one "
                    "ball about the IRS reference element q_r, the far-field model's region) | every_element "
                    "(one ball about every element: the jammer at least r_min from each, the exact model's "
                    "region); null: the channel model's own (far_field: reference_element, exact: every_element)")

    @model_validator(mode="before")
    @classmethod
    def _legacy_channel_model(cls, data):
        """config.json files written while the channel model was an evaluator setting carry
        ``evaluation.channel_model: far_field``, which is the default ``scenario.channel_model``: it is
        dropped. Any other value is refused, naming the field that replaced it."""
        if isinstance(data, dict) and "channel_model" in data:
            if data["channel_model"] != "far_field":
                raise ValueError(f"evaluation.channel_model = {data['channel_model']!r}: the channel model is now "
                                 "scenario.channel_model (far_field | exact), set for the design and the evaluation")
            data = {k: v for k, v in data.items() if k != "channel_model"}
        return data


IRS_M_OFFSET_M = (1.0, 0.0, 5.0)     # the paper's IRS-M (251, 50, 5) minus its jammer centre (250, 50, 0)


def near_jammer_index(spec: str, where: str) -> int | None:
    """The jammer of a 'near_jammer[:k]' deployment: k, or None for the strongest; ValueError naming ``where``."""
    head, _, index = spec.partition(":")
    if head != "near_jammer" or (index and not index.isdigit()):
        raise ValueError(f"{where} = {spec!r}: a deployment is a position [x, y, z] (metres) or 'near_jammer' / "
                         "'near_jammer:k' (k a 0-based jammer index)")
    return int(index) if index else None


def near_jammer_position(jammers: list, spec: str, where: str) -> list[float]:
    """The IRS position of a 'near_jammer[:k]' deployment for the jammers [(centre, radius m, power dBm), ...]:
    jammer k's (default: the strongest's) centre plus IRS_M_OFFSET_M."""
    k = near_jammer_index(spec, where)
    if k is None:
        k = max(range(len(jammers)), key=lambda i: (jammers[i][2], -i))
    if not 0 <= k < len(jammers):
        raise ValueError(f"{where} = {spec!r}: jammer index {k} is out of range (there are {len(jammers)} jammers)")
    return [float(c + o) for c, o in zip(jammers[k][0], IRS_M_OFFSET_M)]


def _unique_non_empty(name: str, values: list) -> list:
    if len(values) == 0:
        raise ValueError(f"sweep axis {name} is empty; give at least one value")
    seen = set()
    for v in values:
        key = tuple(v) if isinstance(v, (list, tuple)) else v
        if key in seen:
            raise ValueError(f"sweep axis {name} has the duplicate value {v!r}")
        seen.add(key)
    return values


class SweepParams(_Strict):
    """The axes of a figure's sweep; every combination is one design run (a "point").

    ``schemes`` entries are ``scheme`` or ``scheme@deployment`` with a deployment named in
    ``deployments`` (e.g. ``proposed@irs_g``); ``no_irs`` takes none. Axes left null keep the base value.
    """

    deployments: dict[str, Vec3 | str] = Field(
        default_factory=dict,
        description="named IRS positions, metres, or 'near_jammer' / 'near_jammer:k': the IRS-M of a chosen jammer, "
                    "its nominal centre plus the paper's IRS-M offset (1, 0, 5) m (k a 0-based index into the jammers; "
                    "near_jammer alone: the strongest, the highest power, the lowest index among equals)")
    schemes: list[str] = Field(description="scheme or scheme@deployment")
    jammer_radius_m: list[NonNegativeFloat] = Field(description="D_m values, metres")
    jammer_power_dbm: list[FiniteFloat] | None = Field(default=None, description="p_m values, dBm")
    irs_elements: list[tuple[Annotated[int, Field(ge=1, le=64)], Annotated[int, Field(ge=1, le=64)]]] | None = Field(
        default=None, description="(Lx, Lz) per point")
    min_irs_distance_m: list[NonNegativeFloat] | None = Field(
        default=None, description="re-evaluation axis: admissible jammer-IRS distances, metres")
    phase_bits: list[Annotated[int, Field(strict=True, ge=MIN_PHASE_BITS, le=MAX_PHASE_BITS)] | None] | None = Field(
        default=None, description=f"design.phase_bits per point: b in {MIN_PHASE_BITS}..{MAX_PHASE_BITS}, or null "
                                  "for continuous phases (quantised takes only the b values, no_irs none)")
    n_jammers: list[Annotated[int, Field(strict=True, ge=1, le=MAX_JAMMERS)]] | None = Field(
        default=None, description="K per point: the first K jammers of scenario.jammers (which must hold at least "
                                  "the largest K); jammer 0 is the one the other axes vary")

    @model_validator(mode="after")
    def _axes(self):
        for name, value in self.deployments.items():
            if isinstance(value, str):
                near_jammer_index(value, f"sweep.deployments.{name}")
        _unique_non_empty("sweep.schemes", self.schemes)
        _unique_non_empty("sweep.jammer_radius_m", self.jammer_radius_m)
        for name in ("jammer_power_dbm", "irs_elements", "min_irs_distance_m", "phase_bits", "n_jammers"):
            if getattr(self, name) is not None:
                _unique_non_empty(f"sweep.{name}", getattr(self, name))
        for label in self.schemes:
            scheme, _, dep = label.partition("@")
            _check_scheme(scheme, f"sweep.schemes: {label!r}")
            if scheme == "no_irs" and dep:
                raise ValueError(f"sweep.schemes: {label!r}: no_irs takes no IRS deployment")
            if scheme != "no_irs" and dep and dep not in self.deployments:
                raise ValueError(f"sweep.schemes: {label!r}: deployment {dep!r} is not in sweep.deployments "
                                 f"({', '.join(self.deployments) or 'none'})")
            if scheme == "quantised" and self.phase_bits is not None and all(b is None for b in self.phase_bits):
                raise ValueError(f"sweep.schemes: {label!r}: quantised needs a b value in sweep.phase_bits "
                                 "(it rounds the continuous design to b bits; null alone gives it no point)")
        return self


class Params(_Strict):
    """A whole parameter file."""

    name: str = Field(min_length=1, description="profile name")
    scenario: ScenarioParams
    radio: RadioParams
    mobility: MobilityParams
    design: DesignParams
    evaluation: EvaluationParams
    assumptions: dict[str, str] = Field(
        default_factory=dict, description="dotted field path -> reason for a value the paper leaves open")
    sweep: SweepParams | None = Field(default=None, description="a figure's sweep (see irs_lib.pipeline.sweeps)")

    @field_validator("assumptions")
    @classmethod
    def _paths_exist(cls, value: dict[str, str]):
        for path, reason in value.items():
            if not _schema_has_path(cls, path.split(".")):
                raise ValueError(f"assumption names {path!r}, which is not a parameter")
            if not str(reason).strip():
                raise ValueError(f"assumption {path!r} has an empty reason")
        return value

    @model_validator(mode="after")
    def _consistent(self):
        sc, mob, des, ev = self.scenario, self.mobility, self.design, self.evaluation
        h = sc.uav_height_m
        for key in ("q_start_m", "q_end_m"):
            z = getattr(sc, key)[2]
            if abs(z - h) > 1e-9:
                raise ValueError(f"scenario.{key}: z = {z} must equal scenario.uav_height_m = {h} (fixed height)")
        n = round(mob.flight_time_s / mob.dt_s)
        reach = n * mob.v_max_mps * mob.dt_s
        dist = math.dist(sc.q_start_m, sc.q_end_m)
        if dist > reach * (1 + 1e-12):
            raise ValueError(
                f"scenario.q_end_m is unreachable: |q_end - q_start| = {dist:.2f} m > N * v_max_mps * dt_s = "
                f"{n} * {mob.v_max_mps} * {mob.dt_s} = {reach:.2f} m; raise mobility.flight_time_s or v_max_mps"
            )
        self._check_jammer_list()
        if self.sweep is not None and self.sweep.n_jammers is not None:
            listed = len(sc.jammers or ())
            if max(self.sweep.n_jammers) > listed:
                raise ValueError(f"sweep.n_jammers = {list(self.sweep.n_jammers)}: K = {max(self.sweep.n_jammers)} "
                                 f"needs at least that many scenario.jammers (it lists {listed}); each point takes "
                                 "the first K")
        if self.sweep is not None:
            for name, value in self.sweep.deployments.items():
                if isinstance(value, str):
                    near_jammer_position(self.jammer_list(), value, f"sweep.deployments.{name}")
        for k, (centre, radius, _) in enumerate(self.jammer_list()):
            top = centre[2] + radius
            if top >= h:
                name = "scenario.jammer_radius_m" if k == 0 else f"scenario.jammers[{k}].radius_m"
                raise ValueError(
                    f"{name} = {radius}: "
                    f"the hemisphere reaches z = {top} >= uav_height_m = {h}; "
                    "the S-procedure bound needs the UAV above the uncertainty ball "
                    "(jammer_center z + radius < uav_height_m)"
                )
        if des.p2_method == "maxmin" and len(self.jammer_list()) > 1:
            raise ValueError("design.p2_method = maxmin with several scenario.jammers: the max-min refinement "
                             "maximises the worst single sample, not the summed interference; use bcd, sdr or sdr_fast")
        if sc.channel_model == "exact" and ev.jammer_exclusion == "reference_element":
            raise ValueError(
                "evaluation.jammer_exclusion = reference_element with scenario.channel_model = exact: the ball about "
                "the reference element leaves the far elements admissible, where the exact jamming gain is unbounded "
                "(1 / d_mr,l); use every_element or null")
        if des.warm_start == "far_field" and sc.channel_model != "exact":
            raise ValueError(f"design.warm_start = far_field needs scenario.channel_model = exact (got "
                             f"{sc.channel_model!r}): it designs on the far-field model, then on the exact one")
        if des.scheme == "no_irs" and sc.irs is not None:
            raise ValueError("scenario.irs must be null for design.scheme = 'no_irs' (got an IRS position)")
        if des.scheme != "no_irs" and sc.irs is None:
            raise ValueError(f"design.scheme = {des.scheme!r} needs scenario.irs (got null)")
        if sc.irs is not None:
            gn_gap = math.dist(sc.irs.position_m, sc.gn_m)
            if gn_gap < self.radio.wavelength_m:
                raise ValueError(
                    f"scenario.irs.position_m is {gn_gap:.3g} m from scenario.gn_m: the line-of-sight model needs "
                    f"at least one wavelength (radio.wavelength_m = {self.radio.wavelength_m}) between them"
                )
            exclusion = ev.jammer_exclusion or default_exclusion(sc.channel_model)
            centres = [tuple(sc.irs.position_m)]                 # the exclusion balls' centres, metres
            if exclusion == "every_element":
                centres = [tuple(a + b for a, b in zip(sc.irs.position_m, o)) for o in self._element_offsets_m()]
            for k, (centre, radius, _) in enumerate(self.jammer_list()):
                which = "the jammer's" if k == 0 else f"scenario.jammers[{k}]'s"
                gap = min(math.dist(c, centre) for c in centres)
                if gap < ev.jammer_irs_min_distance_m:
                    raise ValueError(
                        f"evaluation.jammer_irs_min_distance_m = {ev.jammer_irs_min_distance_m} exceeds the distance "
                        f"{gap:.3f} m from the IRS ({exclusion.replace('_', ' ')}) to {which} nominal centre: "
                        "the centre must be admissible"
                    )
                share = admissible_fraction(centre, radius, sc.irs.position_m, ev.jammer_irs_min_distance_m,
                                            exclusion_offsets_m=self._element_offsets_m()
                                            if exclusion == "every_element" else None)
                if share < MIN_ADMISSIBLE_SHARE:
                    raise ValueError(
                        f"evaluation.jammer_irs_min_distance_m = {ev.jammer_irs_min_distance_m} leaves "
                        f"{100 * share:.2f} % of {which} hemisphere admissible "
                        f"(need >= {100 * MIN_ADMISSIBLE_SHARE:g} %); lower it or move scenario.irs"
                    )
        return self

    def jammer_list(self) -> list[tuple[tuple, float, float]]:
        """The K jammers as (centre (x, y, z) m, radius m, power dBm): ``scenario.jammers``, or the one jammer of
        the single-jammer keys."""
        sc = self.scenario
        if sc.jammers is None:
            return [(tuple(sc.jammer_center_m), float(sc.jammer_radius_m), float(self.radio.jammer_power_dbm))]
        return [(tuple(j.center_m), float(j.radius_m), float(j.power_dbm)) for j in sc.jammers]

    def _check_jammer_list(self) -> None:
        """scenario.jammers[0] is the jammer of the single-jammer keys: refuse a disagreement in one line."""
        sc = self.scenario
        if sc.jammers is None:
            return
        first = sc.jammers[0]
        single = (tuple(sc.jammer_center_m), float(sc.jammer_radius_m), float(self.radio.jammer_power_dbm))
        given = (tuple(first.center_m), float(first.radius_m), float(first.power_dbm))
        if given != single:
            raise ValueError(
                f"scenario.jammers[0] = (center_m {list(given[0])}, radius_m {given[1]}, power_dbm {given[2]}) "
                f"conflicts with scenario.jammer_center_m / jammer_radius_m / radio.jammer_power_dbm = "
                f"({list(single[0])}, {single[1]}, {single[2]}): jammers[0] is that jammer, make them agree "
                "(or drop scenario.jammers)")

    def _element_offsets_m(self):
        """p_l - q_r of the IRS elements, (L, 3) metres (irs_lib.model.exact.element_offsets_m)."""
        irs, ra = self.scenario.irs, self.radio
        return element_offsets_m(irs.lx, irs.lz, ra.element_spacing_wavelengths * ra.wavelength_m)


def _schema_has_path(model: type[BaseModel], parts: list[str]) -> bool:
    """True when the dotted path names a field of the (nested) pydantic model."""
    if not parts:
        return True
    field = model.model_fields.get(parts[0])
    if field is None:
        return False
    if len(parts) == 1:
        return True
    ann = field.annotation
    for candidate in getattr(ann, "__args__", (ann,)):
        if isinstance(candidate, type) and issubclass(candidate, BaseModel):
            return _schema_has_path(candidate, parts[1:])
    return False
