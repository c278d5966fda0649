"""Atomic file output: write to a temporary name in the same folder, fsync, rename into place.

A reader (or a later ``dvc repro``) never sees a half-written file: either the old file, no file,
or the complete new one. Writers also produce byte-identical files for identical content (no
timestamps: the .npz writer fixes the zip entry dates). A write that runs out of space (ENOSPC, or a
quota: EDQUOT) removes its temporary and raises :class:`~irs_lib.core.errors.DiskFullError` naming the
file, instead of an OSError from deep inside the writer.
"""

from __future__ import annotations

import errno
import io
import json
import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from irs_lib.core.errors import DiskFullError

_UMASK = os.umask(0)
os.umask(_UMASK)
NO_SPACE = (errno.ENOSPC, errno.EDQUOT)


def is_disk_full(exc: BaseException) -> bool:
    """Whether an exception is a write that ran out of space (ENOSPC, EDQUOT)."""
    return isinstance(exc, DiskFullError) or (isinstance(exc, OSError) and exc.errno in NO_SPACE)


def disk_full(path: str | Path) -> DiskFullError:
    """The error for a file that could not be written for lack of space, naming it."""
    return DiskFullError(f"{path}: no space left on device; free space (or move the results) and rerun")


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Atomically write ``data`` to ``path`` (its folder is created)."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        if is_disk_full(exc):
            raise disk_full(path) from None
        raise
    try:
        os.chmod(tmp, 0o666 & ~_UMASK)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if is_disk_full(exc):
            raise disk_full(path) from None
        raise
    return path


def write_text(path: str | Path, text: str) -> Path:
    return write_bytes(path, text.encode("utf-8"))


def to_json_text(obj) -> str:
    """Canonical JSON (sorted keys, fixed indentation, NaN written as null)."""
    return json.dumps(_nan_to_none(obj), indent=2, sort_keys=True, allow_nan=False) + "\n"


def write_json(path: str | Path, obj) -> Path:
    return write_text(path, to_json_text(obj))


def _nan_to_none(obj):
    if isinstance(obj, float):
        return None if obj != obj or obj in (float("inf"), float("-inf")) else obj
    if isinstance(obj, dict):
        return {str(k): _nan_to_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_nan_to_none(v) for v in obj]
    if isinstance(obj, np.generic):
        return _nan_to_none(obj.item())
    if isinstance(obj, np.ndarray):
        return _nan_to_none(obj.tolist())
    return obj


def npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """An .npz archive (readable by numpy.load) with fixed entry dates, so equal arrays give equal bytes."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_STORED) as zf:
        for name in sorted(arrays):
            arr_buf = io.BytesIO()
            np.lib.format.write_array(arr_buf, np.ascontiguousarray(arrays[name]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.external_attr = 0o644 << 16
            zf.writestr(info, arr_buf.getvalue())
    return buf.getvalue()


def write_npz(path: str | Path, arrays: dict[str, np.ndarray]) -> Path:
    return write_bytes(path, npz_bytes(arrays))


def remove_stale_temporaries(folder: str | Path) -> int:
    """Delete temporary files a killed writer left in folder (``.NAME.*.tmp``); returns how many."""
    folder = Path(folder)
    if not folder.is_dir():
        return 0
    n = 0
    for f in folder.glob(".*.tmp"):
        f.unlink(missing_ok=True)
        n += 1
    return n
