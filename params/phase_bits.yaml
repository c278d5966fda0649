# b-bit IRS phases (not in the paper): average rate versus the phase resolution b in {1, 2, 3, continuous}
# at Fig. 4's operating point (p_m = 15 dBm), D_m = 0 and 20, IRS-G and IRS-M; the design for the alphabet
# (proposed with design.phase_bits) against the continuous design rounded to it (quantised), w/o IRS as the
# reference. L is the profile's: 10 x 10 (L = 100) on the paper profile, 2 x 2 on the smoke profile.
extends: paper.yaml
name: phase_bits
radio:
  jammer_power_dbm: 15.0            # paper: p_m = 15 dBm for Fig. 4
sweep:
  deployments:
    irs_g: [201.0, 100.0, 5.0]
    irs_m: [251.0, 50.0, 5.0]
  schemes: [proposed@irs_g, proposed@irs_m, quantised@irs_g, quantised@irs_m, no_irs]
  jammer_radius_m: [0.0, 20.0]
  phase_bits: [1, 2, 3, null]
assumptions:
  sweep.phase_bits: >-
    The paper designs continuous phases only. b = 1, 2, 3 are the few-bit resolutions studied for practical
    IRS phase shifters; beyond 3 bits a uniform rounding error costs about sinc^2(pi/8) = -0.22 dB of array
    gain (large L), so the curve has nearly reached the continuous one (null) there.
  sweep.schemes: >-
    Two ways to b-bit phases: proposed with design.phase_bits solves P2 over the alphabet in every iteration
    of Algorithm 2; quantised rounds the continuous proposed design's final phases to the alphabet (trajectory
    and power kept, nothing re-optimised), the baseline a designer gets for free. w/o IRS is the reference the
    IRS must beat; it has no phases, so one point per D_m.
  radio.jammer_power_dbm: >-
    The paper has no figure over b; its Fig. 4 operating point (p_m = 15 dBm, the point where it varies L) is
    taken, so the continuous points have Fig. 4's settings at the profile's L.
  scenario.irs.lx: >-
    Not set here, so the profile's array is used: 10 x 10 (L = 100, the paper's largest and its Fig. 2-3 size)
    on the paper profile, where the rounding error of L phases matters most; 2 x 2 on the smoke profile.
