# Fig. 4: average rate versus the number of IRS elements L (p_m = 15 dBm), D_m = 0 and 20.
extends: paper.yaml
name: fig4
radio:
  jammer_power_dbm: 15.0            # paper: p_m = 15 dBm for Fig. 4
sweep:
  deployments:
    irs_g: [201.0, 100.0, 5.0]
    irs_m: [251.0, 50.0, 5.0]
  schemes: [proposed@irs_g, proposed@irs_m, no_irs]
  jammer_radius_m: [0.0, 20.0]
  irs_elements: [[2, 2], [4, 4], [6, 6], [8, 8], [10, 10]]
assumptions:
  sweep.irs_elements: >-
    The paper does not give its L axis. Square arrays Lx = Lz from 2 x 2 (L = 4) to 10 x 10 (L = 100),
    the paper's largest stated size.
