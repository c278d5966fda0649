# A small profile for tests and CI: few slots, a 2 x 2 IRS, few samples. Same geometry as the paper.
extends: paper.yaml
name: smoke
scenario:
  irs:
    lx: 2
    lz: 2
mobility:
  v_max_mps: 60.0
  flight_time_s: 10.0                   # N = 20 slots: 600 m of reach for the 447 m path
design:
  jammer_samples: 40
  max_ao_iterations: 4
  max_alpha_iterations: 10
  max_sca_iterations: 2
  n_randomisations: 10
  sdr_check_slots: 2
evaluation:
  volume_samples: 300
  surface_samples: 100
  mc_samples: 200
  refine_candidates: 2
  refine_iterations: 15
assumptions:
  scenario.irs.lx: Smoke profile, 2 x 2 elements so the tests run in seconds.
  scenario.irs.lz: Smoke profile, 2 x 2 elements so the tests run in seconds.
  mobility.flight_time_s: Smoke profile, N = 20 slots.
