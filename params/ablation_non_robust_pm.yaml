# What the uncertainty-aware design buys along the whole Fig. 3 axis: the non-robust designs (planned
# for D_m = 0, a known jammer position) evaluated at the true D_m = 20, both deployments, against the
# Fig. 3 sweep's robust (proposed) designs at D_m = 20.
extends: fig3.yaml
name: ablation_non_robust_pm
sweep:
  schemes: [non_robust@irs_g, non_robust@irs_m]
  jammer_radius_m: [20.0]
