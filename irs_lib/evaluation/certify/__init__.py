"""A certified worst case over the admissible jammer region, by branch and bound.

For fixed (q, p, theta), under the system's channel model and cascade convention, the per-slot worst case
min_x r_n(x) and the static worst case min_x (1/N) sum_n r_n(x) are minimised over the admissible region
(the hemisphere minus the open exclusion balls around the IRS or its elements,
:class:`irs_lib.model.jammer.JammerRegion`) to within a stated tolerance,
with a certificate: every box of a partition of the region is either bounded below the incumbent's
threshold or split. The bounds are derived in ``docs/certified_worst_case.md``, which also lists the
modules:

- ``certificates``: the result types; ``settings``: :class:`CertifySettings` (tolerance, budgets, ...);
- ``gain_bound``: what a channel model provides (gains at points, bounds over boxes);
  ``far_field``: the far-field channel's gain and box bound (envelope and Taylor); ``exact``: the exact
  (spherical-wave) channel's, element by element; both under either cascade convention; ``jets``: the
  composable derivative bounds they use; ``static_bound``: the lower bounds on the average rate;
  ``rates``: the slot rates as a function of the jamming gain;
- ``boxes``: the partition, the octant split and the box geometry; ``driver``: the one branch and
  bound; ``per_slot``, ``static``, ``worst_case``: the searches; ``problem``: a validated design and the
  bound of its channel model (:func:`check_certifiable` refuses a model or convention without one).

Everything is vectorised over (slot, box) pairs and evaluated in chunks of bounded size, so the
memory is O(chunk * L) whatever N and the number of boxes (the box stack itself holds a few numbers
per box).
"""

from irs_lib.evaluation.certify.certificates import PerSlotCertificate, StaticCertificate, WorstCaseCertificate
from irs_lib.evaluation.certify.per_slot import certify_per_slot
from irs_lib.evaluation.certify.problem import check_certifiable
from irs_lib.evaluation.certify.settings import CertifySettings
from irs_lib.evaluation.certify.static import certify_static
from irs_lib.evaluation.certify.worst_case import certify_worst_case

__all__ = ["CertifySettings", "PerSlotCertificate", "StaticCertificate", "WorstCaseCertificate",
           "certify_per_slot", "certify_static", "certify_worst_case", "check_certifiable"]
