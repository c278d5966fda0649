# Fig. 3: average rate versus the jammer power p_m (L = 100), D_m = 0 and 20.
extends: paper.yaml
name: fig3
sweep:
  deployments:
    irs_g: [201.0, 100.0, 5.0]
    irs_m: [251.0, 50.0, 5.0]
  schemes: [proposed@irs_g, proposed@irs_m, no_irs]
  jammer_radius_m: [0.0, 20.0]
  jammer_power_dbm: [-60.0, -40.0, -20.0, 0.0, 10.0, 20.0, 30.0, 40.0]
assumptions:
  sweep.jammer_power_dbm: >-
    The paper does not give its p_m axis. With 1 MHz of bandwidth the received jamming equals the
    noise near p_m = -40 dBm (p_m rho / d^2 at ~100 m against -109 dBm), so the axis runs from -60 dBm
    (noise-limited) to 40 dBm (jamming-limited) to show both regimes the paper's text describes.
