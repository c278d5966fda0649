"""The ``solve`` and ``reproduce`` commands (registered into the main parser)."""

from __future__ import annotations


def register(sub) -> None:
    """Add the commands that need the design algorithms; filled in as they land."""
    return None
