# K jammers (not in the paper): the certified rate with K = 1, 2, 3 jammers transmitting at once, IRS-G, IRS-M
# (the IRS next to the strongest jammer) and w/o IRS, at the paper's p_m = 30 dBm and D_m = 20 m. Jammer 0 is
# the paper's (the single-jammer keys); K takes the first K of scenario.jammers. The per-slot worst rate is
# the headline; the static worst case is reported as its certified bracket with the converged flag.
extends: paper.yaml
name: jammers
scenario:
  jammers:
    - {center_m: [250.0, 50.0, 0.0], radius_m: 20.0, power_dbm: 30.0}    # paper: q_m, D_m = 20, p_m = 30 dBm
    - {center_m: [100.0, 80.0, 0.0], radius_m: 20.0, power_dbm: 27.0}
    - {center_m: [320.0, 190.0, 0.0], radius_m: 20.0, power_dbm: 24.0}
sweep:
  deployments:
    irs_g: [201.0, 100.0, 5.0]
    irs_m: near_jammer
  schemes: [proposed@irs_g, proposed@irs_m, no_irs]
  jammer_radius_m: [20.0]
  n_jammers: [1, 2, 3]
assumptions:
  scenario.jammers: >-
    The paper has one jammer. Jammer 0 is its (250, 50, 0), D_m = 20 m, p_m = 30 dBm, 71 m from the point
    above the GN where the UAV hovers. The others sit beside the legs of the flight q0 -> above the GN -> qN
    (Algorithm 2's initial trajectory), so that each hurts another part of it, inside the paper's 400 m x
    200 m area: jammer 1 at (100, 80, 0), 27 m beside the first leg, jammer 2 at (320, 190, 0), 27 m beside
    the last leg. Each has the paper's robust radius
    D = 20 m, and a lower power than the one before (27 dBm, 24 dBm: half, a quarter), so that jammer 0 stays
    the strongest and the figure shows what each added, weaker jammer costs.
  sweep.n_jammers: >-
    K = 1 (the paper's case: the point equals the single-jammer configuration, the list's first entry being
    the single keys' jammer), 2 and 3: each point takes the first K of scenario.jammers, all transmitting at
    once (the interference is their sum).
  sweep.jammer_radius_m: >-
    D_m = 20 m only, the paper's robust case (Figs. 3-4); with D_m = 0 every jammer's position would be known
    and the worst cases would need no search.
  radio.jammer_power_dbm: >-
    Not set here, so the paper's p_m = 30 dBm (Fig. 2; Fig. 3 at L = 100), a jamming-limited operating point
    where added jammers matter.
  sweep.deployments: >-
    IRS-G is the paper's (201, 100, 5); IRS-M is near_jammer, the paper's IRS-M offset (1, 0, 5) m from the
    strongest jammer's centre: jammer 0 at every K (the others are weaker), so the paper's (251, 50, 5).
