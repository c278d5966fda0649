"""The P2 methods, the one list that the schema, Algorithm 1's dispatch and the docs share.

- ``bcd``: P2.3 by exact element-wise coordinate ascent (:mod:`irs_lib.solvers.phases.bcd`);
- ``sdr``: the paper's SDR P2.5 through cvxpy (:mod:`irs_lib.solvers.phases.sdr`);
- ``sdr_fast``: P2.5 by the structured interior-point method (:mod:`irs_lib.solvers.phases.ipm`);
- ``align``: phases co-phasing the GN's reflected paths with its direct path (closed form);
- ``random``: uniform random phases (a benchmark);
- ``maxmin``: beyond the paper, the worst sampled jammer position maximised directly.
"""

P2_METHODS = ("bcd", "sdr", "sdr_fast", "align", "random", "maxmin")
