# Fig. 2: trajectories of IRS-G, IRS-M and w/o IRS for D_m = 0 and 20 (L = 100, p_m = 30 dBm).
extends: paper.yaml
name: fig2
sweep:
  deployments:
    irs_g: [201.0, 100.0, 5.0]    # paper: "IRS-G", near the GN
    irs_m: [251.0, 50.0, 5.0]     # paper: "IRS-M", near the jammer
  schemes: [proposed@irs_g, proposed@irs_m, no_irs]
  jammer_radius_m: [0.0, 20.0]
