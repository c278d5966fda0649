"""``python -m irs_lib view DIR [--web] [--bind ADDR]``: a run's recording ``DIR/run.rrd`` in the rerun viewer
of this environment (the ``rerun`` executable beside the Python running this); ``--web`` serves the web
viewer instead (for a machine without a display) and prints its URL."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from urllib.parse import quote

from irs_lib.core.errors import IrsLibError, SolutionError
from irs_lib.io.run import RECORDING_FILE
from irs_lib.io.viewer_address import GRPC_PORT, VIEWER_BIND, WEB_VIEWER_PORT


def viewer_argv(run_dir, web: bool = False, web_port: int = WEB_VIEWER_PORT, grpc_port: int = GRPC_PORT,
                bind: str = VIEWER_BIND) -> list[str]:
    """The command line that shows ``run_dir/run.rrd``: this environment's ``rerun`` executable on the file,
    with ``web`` plus ``--serve-web`` (a web viewer over HTTP on ``web_port``, fed by a gRPC server on
    ``grpc_port``; no display needed). Its servers listen on ``bind`` only (rerun's ``--bind``: both the
    web viewer and the gRPC server; 127.0.0.1 unless asked). Raises SolutionError when the directory has
    no recording."""
    rrd = Path(run_dir) / RECORDING_FILE
    if not rrd.is_file():
        raise SolutionError(f"{rrd}: no recording here (not a run directory, or it was written with --no-rrd)")
    rerun = Path(sys.executable).parent / "rerun"
    if not rerun.is_file():
        raise IrsLibError(f"{rerun}: the rerun viewer is missing (install the environment from environment.lock)")
    argv = [str(rerun), str(rrd), "--bind", bind]
    if web:
        argv += ["--serve-web", "--web-viewer-port", str(web_port), "--port", str(grpc_port)]
    return argv


def _url_host(bind: str) -> str:
    """The host a browser reaches a server bound to ``bind`` at (a wildcard address: this machine)."""
    return "localhost" if bind in ("0.0.0.0", "::", "") else f"[{bind}]" if ":" in bind else bind


def web_viewer_url(web_port: int = WEB_VIEWER_PORT, grpc_port: int = GRPC_PORT, host: str = "localhost") -> str:
    """The address of the web viewer that ``viewer_argv(..., web=True)`` serves (the page connects to the gRPC port)."""
    return f"http://{host}:{web_port}/?url={quote(f'rerun+http://{host}:{grpc_port}/proxy', safe='')}"


def run(args) -> int:
    argv = viewer_argv(args.dir, args.web, args.web_port, args.grpc_port, args.bind)
    if args.web:
        host = _url_host(args.bind)
        print(f"web viewer: {web_viewer_url(args.web_port, args.grpc_port, host)} (listening on {args.bind} only)\n"
              f"  from another machine, forward both ports first: ssh -L {args.web_port}:{host}:{args.web_port} "
              f"-L {args.grpc_port}:{host}:{args.grpc_port} THIS_HOST; Ctrl-C stops the server", flush=True)
    try:
        return subprocess.run(argv).returncode
    except KeyboardInterrupt:
        return 0
