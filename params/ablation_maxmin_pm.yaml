# Ablation of the paper's robust phase heuristic on the Fig. 3 axis: P2 by true max-min over the jammer
# samples (design.p2_method = maxmin, beyond the paper) instead of the eq. (12) weights, both deployments,
# D_m = 20. Compared point by point with the Fig. 3 sweep's proposed designs (report, notebook ablations).
extends: fig3.yaml
name: ablation_maxmin_pm
design:
  p2_method: maxmin
sweep:
  schemes: [proposed@irs_g, proposed@irs_m]
  jammer_radius_m: [20.0]
