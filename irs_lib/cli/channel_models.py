"""``python -m irs_lib channel-models --out CSV``: every final design of the figure sweeps under both IRS
channel models (far field and exact spherical wave), the four rates and the points where they differ by
more than 5 %."""

from __future__ import annotations

import time

import pandas as pd

from irs_lib.io import atomic
from irs_lib.pipeline.channel_model_cache import CHANNEL_MODEL_SWEEPS, channel_model_sweep


def run(args) -> int:
    t0 = time.perf_counter()
    table = channel_model_sweep(args.results, args.sweeps or CHANNEL_MODEL_SWEEPS, args.cache, workers=args.workers)
    atomic.write_text(args.out, table.to_csv(index=False, float_format="%.12g"))
    n = table.attrs
    flagged = table.groupby(["sweep", "point"])["exact_differs"].any() if len(table) else pd.Series(dtype=bool)
    print(f"channel models: {len(flagged)} designs ({n['computed']} computed, {n['reused']} reused), "
          f"{int(flagged.sum())} "
          f"differ by more than 5 % in some rate, {time.perf_counter() - t0:.1f} s -> {args.out}")
    return 0
