"""``python -m benchmarks.reproduce``: the wall time of every stage of one ``make reproduce``.

Runs a command (default ``make reproduce``) in a checkout (``--repo``, default this repository; for the cold
measurement a fresh ``git clone`` without ``.venv``), reads its output as it comes and stamps each line DVC
prints when a stage starts (``Running stage 'NAME':``). A stage's time runs from its line to the next one (the
last stage's to the end of the command); the time before the first stage is the set-up (the ``.venv`` build of
a fresh clone, DVC's start). For a sweep stage the table adds the points its directory holds (with, in
parentheses, how many of them were copied from another sweep's identical point: ``timing.json``'s
``computed_in``) and the summed wall time of the ones it computed (``timing.json``'s ``wall_s``): the points run
in parallel inside the stage, so that sum exceeds the stage's time by about the number of worker processes.

The machine's speed (:mod:`benchmarks.machine_speed`) is measured before and after the command and written under
the table: a shared machine's speed drifts, and runs are compared only at equal speed.

The table (markdown) is printed and written to ``--out`` (default ``reports/reproduce.md``, atomically); the
command's own output goes to ``--log`` (default ``reports/reproduce.log``). Exit status: the command's.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

from benchmarks.machine_speed import describe, loop_cpu_s
from irs_lib.io import atomic

ROOT = Path(__file__).resolve().parents[1]
STAGE_START = re.compile(r"Running stage '([^']+)'")
SWEEP = re.compile(r"sweep@(.+)")


def stage_times(lines: list[tuple[float, str]], t_end: float) -> tuple[float, list[tuple[str, float]]]:
    """From (time s, line) pairs of a ``dvc repro`` log and the time the command ended: the set-up time before
    the first stage and each stage's (name, wall s), in the order they ran."""
    starts = [(t, m.group(1)) for t, line in lines if (m := STAGE_START.search(line))]
    if not starts:
        return t_end, []
    ends = [t for t, _ in starts[1:]] + [t_end]
    return starts[0][0], [(name, end - t) for (t, name), end in zip(starts, ends)]


def sweep_points(repo: Path, stage: str) -> tuple[int, int, float] | None:
    """A sweep stage's points (directories with a timing.json), how many were copied from another sweep
    (``computed_in``: their wall time is the other sweep's) and the summed wall time (s) of the others; None for
    a stage that is not a sweep."""
    m = SWEEP.fullmatch(stage)
    if m is None:
        return None
    timings = [json.loads(f.read_text()) for f in (repo / "results" / m.group(1)).glob("*/timing.json")]
    copied = sum("computed_in" in t for t in timings)
    return len(timings), copied, float(sum(t.get("wall_s", 0.0) for t in timings if "computed_in" not in t))


def table(repo: Path, setup_s: float, stages: list[tuple[str, float]], total_s: float, command: str) -> str:
    """The markdown table of one run: set-up, every stage with its share of the total, sweep points, total."""
    rows = ["| stage | wall (s) | share | points | summed wall of the computed points (s) |", "|---|---|---|---|---|",
            f"| set-up (before the first stage) | {setup_s:.0f} | {setup_s / total_s:.0%} | | |"]
    for name, wall in stages:
        pts = sweep_points(repo, name)
        extra = (f"{pts[0]}{f' ({pts[1]} copied)' if pts[1] else ''} | {pts[2]:.0f}" if pts else " | ")
        rows.append(f"| {name} | {wall:.0f} | {wall / total_s:.0%} | {extra} |")
    rows.append(f"| **total** | **{total_s:.0f}** ({total_s / 60:.1f} min) | | | |")
    head = (f"`{command}` in `{repo}`: {len(stages)} stages, {os.cpu_count()} cores, "
            f"{time.strftime('%Y-%m-%d %H:%M', time.gmtime())} UTC.")
    return head + "\n\n" + "\n".join(rows) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.reproduce", description=__doc__.split("\n")[0])
    parser.add_argument("--repo", default=str(ROOT), help="the checkout to run in (default: this repository)")
    parser.add_argument("--out", default=str(ROOT / "reports" / "reproduce.md"))
    parser.add_argument("--log", default=str(ROOT / "reports" / "reproduce.log"))
    parser.add_argument("command", nargs="*", default=["make", "reproduce"], help="default: make reproduce")
    args = parser.parse_args(argv)
    repo = Path(args.repo).resolve()
    lines: list[tuple[float, str]] = []
    Path(args.log).parent.mkdir(parents=True, exist_ok=True)
    speed_before = describe(loop_cpu_s())
    t0 = time.perf_counter()
    with open(args.log, "w") as log:
        proc = subprocess.Popen(args.command, cwd=repo, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                bufsize=1)
        for line in proc.stdout:
            lines.append((time.perf_counter() - t0, line))
            log.write(line)
            log.flush()
            if STAGE_START.search(line):
                print(f"{lines[-1][0]:7.0f} s  {line.strip()}", flush=True)
        rc = proc.wait()
    total = time.perf_counter() - t0
    setup, stages = stage_times(lines, total)
    text = table(repo, setup, stages, total, " ".join(args.command))
    text += f"\nMachine speed: {speed_before} before, {describe(loop_cpu_s())} after.\n"
    if rc != 0:
        text += f"\nThe command failed (exit status {rc}); see {args.log}.\n"
    print(text)
    atomic.write_text(args.out, text)
    return rc


if __name__ == "__main__":
    sys.exit(main())
