"""The address of a rerun viewer: rerun's default gRPC address, the address this package's viewers listen
on, parsing an address and asking whether something listens there. No rerun import: the command line
validates ``--connect`` with it before anything heavy is loaded (:mod:`irs_lib.io.recording` streams)."""

from __future__ import annotations

import socket
from urllib.parse import urlsplit

from irs_lib.core.errors import IrsLibError

GRPC_PORT = 9876            # rerun's default port of its gRPC server (rr.connect_grpc, rerun --connect, --port)
WEB_VIEWER_PORT = 9090      # rerun's default port of its web viewer (--serve-web --web-viewer-port)
DEFAULT_VIEWER_URL = f"rerun+http://127.0.0.1:{GRPC_PORT}/proxy"      # rerun's default address
VIEWER_BIND = "127.0.0.1"   # rerun's own default is 0.0.0.0, every interface: here loopback unless asked


def viewer_address(url: str) -> tuple[str, int]:
    """(host, port) of a viewer's gRPC address ``rerun+http://HOST:PORT/proxy`` (also ``rerun://``,
    ``rerun+https://``; the port defaults to rerun's 9876). Raises IrsLibError naming the address when it
    is not one."""
    parts = urlsplit(url)
    try:
        port = parts.port or GRPC_PORT
    except ValueError:
        port = None
    if parts.scheme not in ("rerun", "rerun+http", "rerun+https") or parts.path != "/proxy" or not parts.hostname \
            or port is None:
        raise IrsLibError(f"viewer address {url!r}: expected rerun+http://HOST:PORT/proxy "
                          f"(rerun's default is {DEFAULT_VIEWER_URL})")
    return parts.hostname, port


def viewer_listening(url: str, timeout_s: float = 2.0) -> bool:
    """Whether something accepts connections at the viewer address ``url`` (a TCP connect, nothing sent)."""
    host, port = viewer_address(url)
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            return True
    except OSError:
        return False
