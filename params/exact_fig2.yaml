# Fig. 2 on the exact spherical-wave channel: the figure's axes and settings, designed and certified with each
# IRS element at its own distance, amplitude and phase (docs/model.md), Algorithm 2 started from the far-field
# design. Compared point by point with the Fig. 2 sweep (far field) in the figure, the claims map and the report.
extends: fig2.yaml
name: exact_fig2
scenario:
  channel_model: exact
design:
  warm_start: far_field
assumptions:
  scenario.channel_model: >-
    The GN of IRS-G and the jammer of IRS-M lie inside the array's Fraunhofer distance, where the paper's
    plane-wave expansion (eq. 7-8) does not hold; this sweep repeats Fig. 2 on the spherical wave, each
    element at its own distance, amplitude and phase, to see which of the paper's conclusions survive the
    physical channel. Everything else is Fig. 2's, so a difference is the channel model's.
  design.warm_start: >-
    The exact model's trajectory subproblem is non-convex in more ways than the far-field one (each element's
    phase turns with its own distance), so Algorithm 2 starts from the far-field design of the same point and
    accepts a step only if it raises the exact design-side objective. The far-field design is a good start
    (the two channels agree away from the array) and its certified exact rates are reported beside the run's.
    The scheme without an IRS has no IRS channel: both models are the same there, so its points are designed
    once (warm start none), and its rates equal the far-field sweep's.
