"""The shared vocabulary of the analysis, the figures and the report: scheme labels and their
names, the metric and axis names of the sweep summaries, the thresholds the claims use, and the
verdict words. One place, so a claim, a table, a figure and a sentence say the same thing.

Names only (strings, numbers and one rule on the verdicts); nothing here computes a result. The rule
that names a rate's lower-bound column belongs to the result files
(:func:`irs_lib.io.results.lower_bound_column`).
"""

from __future__ import annotations

from irs_lib.evaluation.channel_models import DIFFERENCE_THRESHOLD as DIFFERENCE_THRESHOLD  # see the thresholds

# -- schemes: the sweep labels of the paper's three schemes and their names in the paper -----------
G, M, W = "proposed@irs_g", "proposed@irs_m", "no_irs"
NAMES = {G: "IRS-G", M: "IRS-M", W: "w/o IRS"}
DEPLOYMENT_NAMES = {"irs_g": "IRS-G", "irs_m": "IRS-M", "": "w/o IRS"}     # by a summary's deployment column
# the b-bit phases' baseline (not the paper's): the continuous design's phases rounded to the alphabet
QG, QM = "quantised@irs_g", "quantised@irs_m"

# -- metrics and axes of the sweep summaries ------------------------------------------------------
METRIC = "rate_per_slot_worst_bps_hz"     # the rate every claim compares (bit/s/Hz)
RATE_UNIT = "bit/s/Hz"
SHORT_RATE = {
    "rate_nominal_bps_hz": "nominal",
    "rate_per_slot_worst_bps_hz": "per-slot worst",
    "rate_static_worst_bps_hz": "static worst",
    "rate_mc_mean_bps_hz": "MC mean",
}
D_KNOWN, D_ROBUST = 0.0, 20.0      # the paper's two uncertainty radii D_m, metres
PM_AXIS, L_AXIS = "jammer_power_dbm", "n_elements"
BITS_AXIS = "phase_bits"        # the b-bit phases' sweep: bits per IRS phase, empty (NaN) for continuous phases
JAMMERS_AXIS = "n_jammers"      # the K jammers' sweep: how many jammers transmit at once
AXIS_SYMBOL = {PM_AXIS: ("p_m", "dBm"), L_AXIS: ("L", ""), BITS_AXIS: ("b", "bits"),
               JAMMERS_AXIS: ("K", "jammers")}     # symbol, unit

# -- thresholds -----------------------------------------------------------------------------------
HOVER_RADIUS_M = 10.0      # "hovers above the GN": horizontal distance <= this
HOVER_SHARE = 0.3          # ... for at least this share of the slots
STRAIGHT_RATIO = 1.10      # "almost straight": path length <= this x |qN - q0|
SATURATION_SHARE = 0.25    # "saturates": the last L step gives < this share of the whole gain
# "b = CLOSE_BITS bits are close to continuous": at most CLOSE_BITS_GAP_BPS_HZ below the continuous design.
# Uniform rounding to 3 bits costs about sinc^2(pi/8) = -0.22 dB of array gain, and a rate loses at most
# log2(10) / 10 = 0.33 bit/s/Hz per dB of SINR: about 0.075 bit/s/Hz; 0.1 leaves room for the designs'
# other differences (their own trajectories and powers)
CLOSE_BITS, CLOSE_BITS_GAP_BPS_HZ = 3, 0.1
# DIFFERENCE_THRESHOLD (imported above): the relative far-field / spherical-wave difference that flags
# a rate, defined beside the comparison that applies it (irs_lib.evaluation.channel_models)

# -- verdicts (irs_lib.analysis.claims explains each) ---------------------------------------------
HOLDS_CERTIFIED, HOLDS_BRACKET, HOLDS = "holds, certified", "holds within the bracket", "holds"
PARTLY, FAILS, NO_DATA = "partly", "does not hold", "no data"
VERDICTS = (HOLDS_CERTIFIED, HOLDS_BRACKET, HOLDS, PARTLY, FAILS, NO_DATA)
# the verdicts' colours, shared by the report's claims table and the claims-map figure
VERDICT_COLOR = {HOLDS_CERTIFIED: "#7cc47c", HOLDS_BRACKET: "#cde8a4", HOLDS: "#cfe8e3", PARTLY: "#fff3c4",
                 FAILS: "#f6d0d0", NO_DATA: "#eeeeee"}


def is_holding(verdict: str) -> bool:
    """True for the three "holds" verdicts."""
    return verdict in (HOLDS_CERTIFIED, HOLDS_BRACKET, HOLDS)
