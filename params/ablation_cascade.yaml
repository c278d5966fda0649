# Ablation of the cascade convention on the Fig. 2 points: the physical reflected channel (both path
# phases add, scenario.cascade_convention = physical) instead of the paper's h_gr^H Gamma h_ru. Each
# point is designed and evaluated under the physical convention and compared with the Fig. 2 point of
# the same scheme and D_m (rates and trajectories). Without an IRS the convention changes nothing, so
# only the IRS schemes run.
extends: fig2.yaml
name: ablation_cascade
scenario:
  cascade_convention: physical
sweep:
  schemes: [proposed@irs_g, proposed@irs_m]
