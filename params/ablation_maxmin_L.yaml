# Ablation of the paper's robust phase heuristic on the Fig. 4 axis (p_m = 15 dBm): P2 by true max-min
# (design.p2_method = maxmin) instead of the eq. (12) weights, both deployments, D_m = 20. Compared point
# by point with the Fig. 4 sweep's proposed designs.
extends: fig4.yaml
name: ablation_maxmin_L
design:
  p2_method: maxmin
sweep:
  schemes: [proposed@irs_g, proposed@irs_m]
  jammer_radius_m: [20.0]
