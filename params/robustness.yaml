# What robustness buys: every scheme at D_m = 20 (L = 100, p_m = 30 dBm), including the non-robust
# designs (planned for D_m = 0) and the benchmarks beyond the paper, each re-evaluated for several
# admissible jammer-IRS distances.
extends: paper.yaml
name: robustness
sweep:
  deployments:
    irs_g: [201.0, 100.0, 5.0]
    irs_m: [251.0, 50.0, 5.0]
  schemes: [proposed@irs_g, proposed@irs_m, no_irs, non_robust@irs_g, non_robust@irs_m, straight_line@irs_g, random_phases@irs_g]
  jammer_radius_m: [20.0]
  min_irs_distance_m: [0.25, 0.5, 1.0, 2.0, 5.0]
assumptions:
  sweep.min_irs_distance_m: >-
    How the worst cases move with the admissible jammer-IRS distance (docs/admissible_region.md): from a
    quarter wavelength-ish 0.25 m up to 5 m (IRS-M is 5.1 m from the nominal centre, the largest value
    that keeps the centre admissible).
