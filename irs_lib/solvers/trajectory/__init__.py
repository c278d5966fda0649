"""The trajectory sub-problem (P3): successive convex approximation with the S-procedure.

Modules: :mod:`.frozen` (the frozen-phase model), :mod:`.bounds` (first-order bounds and the
expansion one SCA step needs), :mod:`.p34` (the convex problem P3.4 with the S-procedure LMI, built
once and re-solved), :mod:`.sca` (the SCA loop). Derivations: docs/p3_trajectory.md.

For fixed powers p (N,) and IRS phases theta (N, L) the paper's P3 maximises the average rate over
the trajectory Q. As the paper does, every channel phase is frozen at a previous trajectory q0 and
only the distances stay variable (the "frozen-phase model", :class:`FrozenModel`):

    signal amplitude    c1[n] / d_gu(q[n]) + c2[n] / d_ru(q[n]),   exact at q0,
    g0_frozen[n]      = z^T M_g z,   z = (1/d_gu, 1/d_ru),   M_g = Re([c1 c2]^H [c1 c2])   (P3.1 C1)
    jamming, D_m = 0:   g_m = z_m^T M_m z_m,  z_m = (1/d_mu, 1/d_ru), the jammer at its centre  (P3.1 C2)
    jamming, D_m > 0:   g_m = (sqrt(rho) / d_mu,min(q) + b4[n] / d_ru(q))^2                 (constructive)
    R_frozen(q)       = (1/N) sum_n log2(1 + p[n] g0_frozen / (p_m g_m + sigma^2)).

With the relative phase of the direct and reflected jamming unknown inside the uncertainty ball the
jamming term is bounded by the constructive sum of its amplitudes (triangle inequality); d_mu,min is
the distance to the closest point of the ball, handled by the S-procedure of eq. (15)-(16).

One SCA step solves the convex problem (P3.4) built at an expansion point q0 (all lengths in units
of ``LENGTH_UNIT_M``, every slack normalised by its value at q0 so the solver sees numbers near 1):

objective (P3.2)  (1/N) sum_n R0 + zeta1 (S - S0) + zeta2 (G - G0), the tangent of log2(1 + 1/(S G))
    (jointly convex for S, G > 0, so the tangent is a global lower bound), with S = S0 s,
    G = G0 g: (1/N) sum_n R0[n] - kappa[n] (s - 1) - kappa[n] (g - 1), kappa = log2(e) gamma/(1+gamma),
    gamma = 1/(S0 G0) the SINR at q0 (:func:`rate_tangent` gives R0, zeta1, zeta2).
C1 (signal)  1/s <= sum_i w_i t_i - 1, from z^T M_g z >= 2 (M_g z0).z - z0^T M_g z0 (tangent of a
    convex quadratic) = g0(q0) (sum_i w_i z_i / z0_i - 1) (:func:`quadratic_tangent_weights`);
    z_i / z0_i is replaced by a LOWER slack tL <= d0/d where w_i >= 0 and by an UPPER slack
    tU >= d0/d where w_i < 0, so the right side stays a lower bound of the signal.
lower slack (eq. 18, xi_1, xi_2)  F(q)/F(q0) <= 3 - 2 tL: the tangent of tL^{-2} at 1
    (:func:`inv_square_tangent`); since t^{-2} >= 3 - 2t for t > 0 this gives tL <= d0 / d.
upper slack (eq. 18, xi_4, sign corrected)  tU^{-2} <= F~(q)/F(q0), F~ the tangent of the convex
    squared distance F at q0 (F~ <= F), so tU >= d0 / d.
C2, D_m > 0  (a t3 + b tU_ru)^2 + sigma^2/G0 <= g, with t3 >= dmin0 / d_mu,min: t3^{-2} <= d / dmin0^2
    and d <= ||q - q_m||^2 for every q_m in the ball, by the S-procedure (eq. 16): the 4x4 LMI
    [[(1+delta) I, q_c - q], [(q_c - q)^T, E~]] >= 0, delta >= 0, with E[n] replaced by its lower
    bound E~ (||q - q_c||^2 replaced by its tangent at q0), which only shrinks the feasible set.
C2, D_m = 0  the normalised form t^T Mt t, Mt = p_m diag(z0) M_m diag(z0) / G0:
    if Mt12 >= 0 it is <= tU^T Mt tU (upper slacks, convex since Mt is PSD), written as
    (r11 tU_mu + r12 tU_ru)^2 + (r22 tU_ru)^2 with Mt = R^T R;
    if Mt12 < 0 the squares take upper slacks and the cross term lower slacks tL >= 0:
    2 Mt12 u v <= 2 Mt12 tL_mu tL_ru <= -2 |Mt12| (tL_mu + tL_ru - 1 - (tL_mu - tL_ru)^2 / 4)
    (:func:`product_lower_bound`, the tangent of ((a+b)^2 - (a-b)^2)/4 in a+b at a+b = 2).
mobility (eq. 3-4)  q[0] = q_start, q[N] = q_end, ||q[n] - q[n-1]|| <= D_max, and optionally
    ||q[n] - q0[n]|| <= trust_region_m.

Every bound is tight at q0, so q0 with the slacks at their exact values is feasible and the
surrogate there equals R_frozen(q0); each SCA step therefore cannot lower R_frozen below the value
at its expansion point. A slot with p[n] = 0 (or a zero signal) has rate 0 for every q: its C1/C2
are made vacuous (s = g = 1 at the optimum) instead of the infeasible 1/S <= 0.
All slacks are kept in a box (``SLACK_MAX`` and friends) so the problem stays bounded; the box
contains the expansion point and restricts the step only where a distance would shrink tenfold or
a squared distance grow 23-fold (3-fold for the lower slacks of a negative cross term).
"""
