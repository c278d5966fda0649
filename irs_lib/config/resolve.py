"""From a validated parameter file to the resolved :class:`~irs_lib.model.system.System`."""

from __future__ import annotations

import numpy as np

from irs_lib.config.schema import Params
from irs_lib.core.units import db_to_linear, dbm_to_w, noise_power_w
from irs_lib.model.channel_model import default_exclusion
from irs_lib.model.system import System


def resolve(params: Params) -> System:
    """Derived quantities, computed once: N, watts, noise power, spacing in metres; the channel model and
    its admissible region (``evaluation.jammer_exclusion``, null: the model's own); jammers 1..K-1 of
    ``scenario.jammers`` in ``System.other_jammers`` (jammer 0 is the single-jammer keys' jammer)."""
    sc, ra, mob, ev = params.scenario, params.radio, params.mobility, params.evaluation
    irs = sc.irs
    return System(
        gn_m=np.asarray(sc.gn_m, dtype=float),
        jammer_center_m=np.asarray(sc.jammer_center_m, dtype=float),
        jammer_radius_m=float(sc.jammer_radius_m),
        irs_m=None if irs is None else np.asarray(irs.position_m, dtype=float),
        irs_lx=0 if irs is None else irs.lx,
        irs_lz=0 if irs is None else irs.lz,
        wavelength_m=float(ra.wavelength_m),
        element_spacing_m=float(ra.element_spacing_wavelengths * ra.wavelength_m),
        rho=float(db_to_linear(ra.rho_db)),
        noise_w=noise_power_w(ra.noise_psd_dbm_per_hz, ra.bandwidth_hz),
        jammer_power_w=float(dbm_to_w(ra.jammer_power_dbm)),
        p_avg_w=float(dbm_to_w(ra.p_avg_dbm)),
        p_max_w=float(dbm_to_w(ra.p_max_dbm)),
        v_max_mps=float(mob.v_max_mps),
        dt_s=float(mob.dt_s),
        n_slots=int(round(mob.flight_time_s / mob.dt_s)),
        q_start_m=np.asarray(sc.q_start_m, dtype=float),
        q_end_m=np.asarray(sc.q_end_m, dtype=float),
        uav_height_m=float(sc.uav_height_m),
        jammer_irs_min_distance_m=float(ev.jammer_irs_min_distance_m),
        cascade_convention=str(sc.cascade_convention),
        channel_model=str(sc.channel_model),
        jammer_exclusion=str(ev.jammer_exclusion or default_exclusion(sc.channel_model)),
        other_jammers=tuple(tuple(float(v) for v in centre) + (float(radius), float(dbm_to_w(power_dbm)))
                            for centre, radius, power_dbm in params.jammer_list()[1:]),
    )
