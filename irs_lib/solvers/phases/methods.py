"""The P2 methods, the one list that the schema, Algorithm 1's dispatch and the docs share.

- ``bcd``: P2.3 by exact element-wise coordinate ascent (:mod:`irs_lib.solvers.phases.bcd`);
- ``sdr``: the paper's SDR P2.5 through cvxpy (:mod:`irs_lib.solvers.phases.sdr`);
- ``sdr_fast``: P2.5 by the structured interior-point method (:mod:`irs_lib.solvers.phases.ipm`);
- ``align``: phases co-phasing the GN's reflected paths with its direct path (closed form);
- ``random``: uniform random phases (a benchmark);
- ``maxmin``: beyond the paper, the worst sampled jammer position maximised directly.

``DISCRETE_P2_METHODS``: the methods that accept b-bit phases (``design.phase_bits``): those that solve
P2.3 at the weights of eq. (12), whose discrete counterpart is :mod:`irs_lib.solvers.phases.discrete`;
``MIN_PHASE_BITS``..``MAX_PHASE_BITS`` the bits allowed.
"""

P2_METHODS = ("bcd", "sdr", "sdr_fast", "align", "random", "maxmin")
DISCRETE_P2_METHODS = ("bcd", "sdr", "sdr_fast")
MIN_PHASE_BITS, MAX_PHASE_BITS = 1, 8
