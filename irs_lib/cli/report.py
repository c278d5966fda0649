"""``python -m irs_lib report --out HTML``: the self-contained report from the result files."""

from __future__ import annotations

from irs_lib.pipeline.report import write_report


def run(args) -> int:
    path = write_report(args.results, args.figures, args.out, args.params, notebooks_dir=args.notebooks)
    print(f"report -> {path}")
    return 0
