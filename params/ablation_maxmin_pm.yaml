# Ablation of the paper's robust phase heuristic on the Fig. 3 axis: P2 by true max-min over the jammer
# samples (design.p2_method = maxmin, beyond the paper) instead of the eq. (12) weights, both deployments,
# D_m = 20. Compared point by point with the Fig. 3 sweep's proposed designs (report, notebook ablations).
extends: fig3.yaml
name: ablation_maxmin_pm
design:
  p2_method: maxmin
evaluation:
  certify_max_boxes_static: 2000000
sweep:
  schemes: [proposed@irs_g, proposed@irs_m]
  jammer_radius_m: [20.0]
assumptions:
  evaluation.certify_max_boxes_static: >-
    Max-min phases flatten the worst case over the jammer's positions, so the static branch and bound
    (each box bounds every slot) refines more boxes before its bracket closes: on the smoke profile
    an IRS-M design with L = 64 needed about a million. Four times the default budget; a search
    that converges stops early, so the budget costs nothing elsewhere.
