"""Typed errors raised by the library.

Every error a user can meet names what went wrong; the CLI turns them into a one-line message and a
non-zero exit status, without a traceback.
"""


class IrsLibError(Exception):
    """Base class of all errors raised on purpose by irs_lib."""


class ConfigError(IrsLibError, ValueError):
    """A parameter is missing, unknown, of the wrong type or out of its allowed range."""


class SolverError(IrsLibError, RuntimeError):
    """A convex solver failed or returned a status other than optimal.

    Attributes
    ----------
    subproblem: which sub-problem failed ("P1", "P2", "P3", ...).
    status: the solver's status string (or the exception text).
    """

    def __init__(self, subproblem: str, status: str, detail: str = ""):
        self.subproblem = subproblem
        self.status = status
        self.detail = detail
        msg = f"{subproblem}: solver status {status!r}"
        if detail:
            msg += f" ({detail})"
        super().__init__(msg)


class SolutionError(IrsLibError, ValueError):
    """A solution directory is missing files or holds arrays of the wrong shape or type."""


class RegionError(ConfigError):
    """The admissible jammer region is empty or too small to sample (the exclusion ball covers it)."""


class ResultFileError(IrsLibError):
    """A result file of the pipeline is missing, truncated or unreadable; the message names the file
    and the command that rebuilds it."""


class CertificationError(IrsLibError, ValueError):
    """The certified evaluator has no bound for a design's channel model or cascade convention: the entry
    point refuses in one line instead of reporting a rate it cannot certify."""


class ClusterError(IrsLibError):
    """The Dask scheduler of a sweep cannot be reached, or was lost while the sweep ran; the message names
    its address (completed points are kept, a rerun computes only the rest)."""


class DiskFullError(IrsLibError, OSError):
    """A result file could not be written for lack of space (ENOSPC, or a quota: EDQUOT); the message names
    the file. Nothing half-written is left under its final name."""


class SweepLockedError(IrsLibError):
    """Another sweep holds the lock of the same results directory; the message names the lock file and its
    holder (pid and host)."""


class MemoryLimitError(IrsLibError):
    """A run needed more memory than its limit (``--max-memory-gb``) allows; the message names the run."""
