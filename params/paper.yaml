# The paper's settings (section IV). Values the paper states are marked "paper"; every value it
# leaves open is listed under `assumptions` with the reason for the choice (the report prints it).
name: paper
scenario:
  q_start_m: [0.0, 0.0, 100.0]          # paper: q0
  q_end_m: [400.0, 200.0, 100.0]        # paper: qN
  uav_height_m: 100.0                   # paper: H_u
  gn_m: [200.0, 100.0, 0.0]             # paper: q_g
  jammer_center_m: [250.0, 50.0, 0.0]   # paper: q_m (nominal centre)
  jammer_radius_m: 20.0                 # paper: D_m in {0, 20}
  irs:
    position_m: [201.0, 100.0, 5.0]     # paper: IRS-G; IRS-M is (251, 50, 5)
    lx: 10
    lz: 10                              # paper: L = 100
  cascade_convention: paper             # paper: h_gr^H Gamma h_ru as printed (eq. 9-10)
  channel_model: far_field              # paper: eq. (7)-(8); exact: the spherical wave, per element
radio:
  p_avg_dbm: 30.0                       # paper: p_bar
  p_max_dbm: 31.76                      # paper: p_max (1.5 W)
  jammer_power_dbm: 30.0                # paper: p_m (Fig. 2, Fig. 3 at L = 100)
  rho_db: -30.0                         # paper: rho = 1e-3
  noise_psd_dbm_per_hz: -169.0          # paper: sigma^2
  bandwidth_hz: 1.0e6
  wavelength_m: 0.3974
  element_spacing_wavelengths: 0.5
mobility:
  v_max_mps: 60.0                       # paper: V_max
  dt_s: 0.5                             # paper: Delta t
  flight_time_s: 50.0
design:
  scheme: proposed
  p2_method: bcd
  jammer_samples: 1000                  # paper: "T = 10^3" read as Algorithm 1's sample count
  mu1: 1.0e-3                           # paper
  mu2: 1.0e-3                           # paper
  max_ao_iterations: 20
  max_alpha_iterations: 30
  max_sca_iterations: 3
  n_randomisations: 100
  sdr_check_slots: 3
  initial_trajectory: via_gn
  trust_region_m: 20.0
  min_trust_region_m: 0.5
  seed: 20220101
evaluation:
  jammer_irs_min_distance_m: 2.0
  volume_samples: 4000
  surface_samples: 1000
  mc_samples: 2000
  refine_candidates: 4
  refine_iterations: 40
  seed: 7
  jammer_exclusion: null                # the model's own region: about q_r (far field), every element (exact)
assumptions:
  scenario.cascade_convention: >-
    The paper prints the reflected amplitude as h_xr^H Gamma h_ru, i.e. conj(h_xr,l) h_ru,l per element,
    while the physical wave accumulates both path phases (h_xr,l h_ru,l). For the GN alone the phases
    absorb the difference (the same optimum), but with a jammer it rotates each element's reflected
    jamming differently, so the designs differ (docs/model.md). The printed form is kept; `physical`
    is the ablation.
  mobility.flight_time_s: >-
    The paper gives no flight time. 50 s (N = 100 slots of 0.5 s) lets the UAV cover the ~447 m path
    q0 -> above the GN -> qN (15 slots at 30 m a slot) and still hover for most of the flight.
  radio.bandwidth_hz: >-
    Turns -169 dBm/Hz into a noise power; 1 MHz (-109 dBm) is the common choice in this literature.
  radio.wavelength_m: >-
    Not given; rho = (lambda / 4 pi)^2 at 1 m with rho = 1e-3 gives lambda = 4 pi sqrt(1e-3) = 0.3974 m
    (about 755 MHz), so the path loss and the array phases describe the same carrier.
  radio.element_spacing_wavelengths: The usual half-wavelength spacing of an IRS.
  scenario.irs.lx: L = 100 arranged as a square 10 x 10 array (the paper gives only L).
  scenario.irs.lz: L = 100 arranged as a square 10 x 10 array (the paper gives only L).
  design.max_ao_iterations: Cap on Algorithm 2 (the paper's j_max is not given); runs stop earlier on mu2.
  design.max_alpha_iterations: Cap on Algorithm 1 (not given); runs stop earlier on mu1.
  design.max_sca_iterations: SCA steps of P3.4 per AO iteration (the paper solves P3.4 once; a few steps tighten it).
  design.n_randomisations: >-
    Gaussian randomisations after the SDR (not given); 100 is common, and in this geometry the
    relaxation is nearly always rank one, so the leading eigenvector already attains the bound.
  design.sdr_check_slots: Slots per run where the SDR bound is solved next to the fast method, to certify its gap.
  design.initial_trajectory: >-
    Algorithm 2 needs a feasible Q^(0), not given: fly straight towards the point above the GN at
    V_max, hover, then fly straight to qN so it arrives exactly at the last slot.
  design.trust_region_m: >-
    P3 freezes the channels' phases at the previous trajectory; they turn by 2 pi every ~0.4 m, so the
    frozen model is only meaningful near it. Each P3 step moves every q[n] by at most 20 m (two thirds of
    a slot's reach); a step the evaluator rejects halves it. Not in the paper.
  design.min_trust_region_m: Algorithm 2 stops once rejected steps have shrunk the trust region below 0.5 m.
  design.seed: Seed of the design's jammer samples and randomisations (any fixed value).
  evaluation.jammer_irs_min_distance_m: >-
    The far-field model's reflected jamming grows like 1 / d_mr as the jammer nears the IRS; IRS-M lies
    inside the D_m = 20 hemisphere. Jammer positions closer to the IRS than the 2 m x 2 m aperture
    of the 10 x 10 array are excluded (the model does not hold there); the report shows how the worst
    case moves with this distance.
  scenario.channel_model: >-
    The paper's channel (eq. 7-8) is a plane wave across the array, expanded to first order about the reference
    element; its IRS-G GN and the IRS-M jammer centre lie 5.1 m from a 10 x 10 array whose Fraunhofer distance
    2 D^2 / lambda is 32.2 m (D the 2.53 m diagonal), so the expansion does not hold there. The printed model
    is kept for the paper's figures; `exact` (the spherical wave, each element at its own distance, amplitude
    and phase) designs and evaluates on the physical channel (docs/model.md).
  evaluation.jammer_exclusion: >-
    null: the channel model's own admissible region. Under the far-field model every element sees the jammer at
    the distance d_mr of the reference element, so one ball of radius r_min about q_r bounds the reflected
    jamming. Under the exact model each element's jamming grows like 1 / d_mr,l and the ball about q_r leaves
    the far elements (up to 2.5 m away) admissible, where a jammer on an element makes the gain unbounded; its
    region keeps the jammer at least r_min from every element (`every_element`), the region the channel-model
    comparison uses. `reference_element` with the exact model is refused.
  evaluation.volume_samples: Dense uniform samples of the design-side worst-case search (independent of the design's samples).
  evaluation.surface_samples: Samples of the design-side search on each boundary surface, where the worst positions lie.
  evaluation.mc_samples: Monte Carlo positions for the mean and 5th percentile.
  evaluation.refine_candidates: Candidates per slot refined by local search.
  evaluation.refine_iterations: Compass-search iterations of the refinement (step halves on failure).
  evaluation.seed: Seed of the reported Monte Carlo positions, different from the design's and the design-side evaluator's.
  evaluation.certify_tolerance_bps_hz: >-
    Every reported worst case (per slot and static) is certified by branch and bound to a bracket of at most
    1e-3 bit/s/Hz, a thousandth of the rates compared in the figures and well below their differences.
  design.acceptance_seed: >-
    Seed of the design-side sampled evaluator that accepts or rejects Algorithm 2's steps; the reported rates
    come from the certified evaluator, so the numbers a design was selected on are never the reported ones.
