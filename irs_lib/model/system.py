"""The resolved system: every quantity the model and the algorithms read, in SI units.

:class:`System` is built once from a validated parameter file (:func:`irs_lib.config.resolve.resolve`)
or read back from a solution directory's ``config.json`` (:meth:`System.from_resolved_dict`). It knows
nothing of YAML or of the schema, so the physics depends only on numbers. Its serialisation is derived
from its fields (``dataclasses.fields``): a field added here is written and read back with no other
change.
"""

from __future__ import annotations

from dataclasses import MISSING, dataclass, fields, replace
from typing import Any

import numpy as np


@dataclass(frozen=True)
class System:
    """Every quantity the model and the algorithms read, in SI units.

    Positions are float64 arrays of shape (3,), metres; ``irs_m`` is None without an IRS (then
    ``irs_lx = irs_lz = 0``). Powers in watts, ``rho`` the linear path gain at 1 m, ``n_slots`` = N.
    ``cascade_convention``: "paper" (the printed h_xr^H Gamma h_ru) or "physical" (the two path
    phases add), :func:`irs_lib.model.gains.cascade_factor`. ``channel_model``: the IRS channel of the
    design and of the evaluation, "far_field" (eq. 7-8) or "exact" (the spherical wave), one class
    each in :mod:`irs_lib.model.channel_model` (a copy under another model: its ``with_channel_model``).
    ``jammer_exclusion``: where the exclusion balls of radius ``jammer_irs_min_distance_m`` sit,
    "reference_element" (one about q_r) or "every_element" (one about each element, the exact model's
    region; :class:`irs_lib.model.jammer.JammerRegion`). Both are absent from config.json files
    written before they existed and read back as the far-field ones.

    Several jammers (``scenario.jammers``): ``jammer_center_m``, ``jammer_radius_m`` and ``jammer_power_w``
    are jammer 0's; ``other_jammers`` holds jammers 1..K-1, each ``(x, y, z, radius_m, power_w)``, empty for
    the paper's one jammer (then nothing reads it). :meth:`jammer_views` gives one single-jammer copy per
    jammer (the same IRS and exclusion, so every single-jammer computation serves each jammer unchanged);
    the interference of a slot is the sum over jammers, sum_k p_k g_k (docs/model.md, "Several jammers").
    """

    gn_m: np.ndarray
    jammer_center_m: np.ndarray
    jammer_radius_m: float
    irs_m: np.ndarray | None
    irs_lx: int
    irs_lz: int
    wavelength_m: float
    element_spacing_m: float
    rho: float
    noise_w: float
    jammer_power_w: float
    p_avg_w: float
    p_max_w: float
    v_max_mps: float
    dt_s: float
    n_slots: int
    q_start_m: np.ndarray
    q_end_m: np.ndarray
    uav_height_m: float
    jammer_irs_min_distance_m: float
    cascade_convention: str = "paper"
    channel_model: str = "far_field"
    jammer_exclusion: str = "reference_element"
    other_jammers: tuple = ()

    @property
    def n_elements(self) -> int:
        """L = Lx * Lz (0 without an IRS)."""
        return 0 if self.irs_m is None else self.irs_lx * self.irs_lz

    @property
    def d_max_m(self) -> float:
        """Longest step per slot, D_max = V_max * dt (eq. 4), metres."""
        return self.v_max_mps * self.dt_s

    @property
    def n_jammers(self) -> int:
        """K, the number of jammers (1: the paper's case)."""
        return 1 + len(self.other_jammers)

    @property
    def jammer_powers_w(self) -> np.ndarray:
        """(K,) the jammers' powers, watts (jammer 0 first)."""
        return np.array([self.jammer_power_w] + [float(j[4]) for j in self.other_jammers])

    @property
    def strongest_jammer(self) -> int:
        """Index of the jammer with the highest power (the lowest index among equals)."""
        return int(np.argmax(self.jammer_powers_w))

    def jammer_views(self) -> list["System"]:
        """One single-jammer copy per jammer, jammer k's centre, radius and power in the single-jammer fields
        and no other jammers: (K,) Systems, the first equal to this one when K = 1."""
        views = [replace(self, other_jammers=())] if self.other_jammers else [self]
        for j in self.other_jammers:
            views.append(replace(self, jammer_center_m=np.array([float(v) for v in j[:3]]),
                                 jammer_radius_m=float(j[3]), jammer_power_w=float(j[4]), other_jammers=()))
        return views

    def with_jammer(self, *, jammer_radius_m: float | None = None, jammer_power_w: float | None = None) -> "System":
        """A copy with another uncertainty radius (every jammer's: e.g. the non-robust design, D = 0 for all)
        or jammer power (jammer 0's)."""
        kwargs = {}
        if jammer_radius_m is not None:
            kwargs["jammer_radius_m"] = float(jammer_radius_m)
            if self.other_jammers:
                kwargs["other_jammers"] = tuple(tuple(j[:3]) + (float(jammer_radius_m), j[4])
                                                for j in self.other_jammers)
        if jammer_power_w is not None:
            kwargs["jammer_power_w"] = float(jammer_power_w)
        return replace(self, **kwargs)

    def resolved_dict(self) -> dict[str, Any]:
        """The ``resolved`` object of config.json: one key per field, JSON types (vectors as lists); ``other_jammers``
        only with several jammers (so a one-jammer config.json is the one written before the field existed)."""
        return {f.name: _to_json(f.type, getattr(self, f.name)) for f in fields(self)
                if not (f.name == "other_jammers" and not self.other_jammers)}

    @classmethod
    def from_resolved_dict(cls, d: dict[str, Any]) -> "System":
        """Inverse of :meth:`resolved_dict` (used when a solution directory is read back); a field with
        a default that the dictionary lacks (written before the field existed) takes its default."""
        return cls(**{f.name: _from_json(f.type, d[f.name]) for f in fields(cls)
                      if f.name in d or f.default is MISSING})


_SCALARS = {"int": int, "float": float, "str": str}


def _to_json(type_name: str, value):
    if type_name == "tuple":                     # other_jammers: [[x, y, z, radius_m, power_w], ...]
        return [[float(x) for x in j] for j in value]
    if "ndarray" in type_name:
        return None if value is None else [float(x) for x in value]
    return _SCALARS[type_name](value)


def _from_json(type_name: str, value):
    if type_name == "tuple":
        return tuple(tuple(float(x) for x in j) for j in value)
    if "ndarray" in type_name:
        return None if value is None else np.asarray(value, dtype=float)
    return _SCALARS[type_name](value)
