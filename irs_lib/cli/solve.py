"""``python -m irs_lib solve PARAMS --out DIR``: the design (Algorithm 2 or a benchmark scheme) written as a run
directory, optionally streamed live to a rerun viewer or run in a memory-capped child process."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from irs_lib.config.loading import load_params
from irs_lib.config.resolve import resolve
from irs_lib.core.errors import ConfigError
from irs_lib.design.schemes import run_scheme
from irs_lib.io.recording import LiveRecording
from irs_lib.io.run import RECORDING_FILE, write_run
from irs_lib.io.viewer_address import DEFAULT_VIEWER_URL
from irs_lib.model.validity import validity_warning
from irs_lib.pipeline.capped_run import run_scheme_capped
from irs_lib.pipeline.resources import PeakMemory


def run(args) -> int:
    params = load_params(args.params, args.overrides)     # validated before any work or output
    if args.max_memory_gb is not None and (args.spawn or args.connect):     # refused before anything is opened
        raise ConfigError("--max-memory-gb runs the design in a capped child process, which cannot stream to a "
                          "viewer: drop --spawn/--connect or the limit (view run.rrd afterwards)")
    live = None
    if args.spawn or args.connect:       # stream to a viewer as Algorithm 2 runs; run.rrd from the same stream
        live = LiveRecording(params, resolve(params), args.connect or DEFAULT_VIEWER_URL,
                             None if args.no_rrd else Path(args.out) / RECORDING_FILE, spawn=args.spawn,
                             bind=args.bind)
        print(f"streaming to the rerun viewer at {live.url}", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    resources = PeakMemory().start().record       # timing.json: the run's peak memory
    try:
        if args.max_memory_gb is not None:
            scheme_run, measured = run_scheme_capped(params, args.max_memory_gb)
            resources = lambda: measured            # noqa: E731 - the capped child's own peak
        else:
            scheme_run = run_scheme(params, progress=not args.quiet,
                                    on_iteration=None if live is None else live.on_iteration)
        wall = time.perf_counter() - t0
        if live is not None:
            live.finish(scheme_run)             # run.rrd in place before write_run writes metrics.json, last
    except BaseException:
        if live is not None:
            live.close()
        raise
    write_run(args.out, scheme_run, wall, rrd=not args.no_rrd and live is None, resources=resources)
    m = scheme_run.metrics()
    print(
        f"{params.name} {m['scheme']}: per-slot worst {m['rate_per_slot_worst_bps_hz']:.4f}, static worst "
        f"{m['rate_static_worst_bps_hz']:.4f}, nominal {m['rate_nominal_bps_hz']:.4f}, "
        f"MC mean {m['rate_mc_mean_bps_hz']:.4f} "
        f"bit/s/Hz; {m['ao_iterations']} iterations, {wall:.1f} s, status {m['status']} -> {args.out}"
    )
    warning = validity_warning(scheme_run.system, m["far_field_validity"])   # one line: a far-field link inside
    if warning:
        print(warning, file=sys.stderr)
    return 0
