"""Atomic file writes: write to a temporary file in the same folder, then rename.

A reader never sees a half-written file, and an interrupted write leaves the old file intact.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from ._errors import PrahvInputError


def _current_umask() -> int:
    """The process umask (read by setting and restoring it)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def check_overwrite(path: str | os.PathLike, *, force: bool) -> Path:
    """Refuse to overwrite an existing file unless `force` is set.

    Raises:
        PrahvInputError: `path` exists and `force` is False, or `path` is a folder or lies
            under a file (so it could never be written).
    """
    p = Path(path)
    _check_writable_location(p)
    if p.exists() and not force:
        raise PrahvInputError(f"{p} already exists; pass --force (force=True) to overwrite it")
    return p


def _check_writable_location(target: Path) -> None:
    """Refuse, before any long work, a target that is a folder or lies under a file."""
    if target.is_dir():
        raise PrahvInputError(f"cannot write {target}: it is a folder (give a file name)")
    for parent in target.parents:
        if parent.exists():
            if not parent.is_dir():
                raise PrahvInputError(f"cannot write {target}: {parent} is a file, not a folder")
            return


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike):
    """Context manager yielding a temporary path; on success it is renamed onto `path`.

    Example:
        >>> import pathlib, shutil, tempfile
        >>> folder = pathlib.Path(tempfile.mkdtemp())
        >>> with atomic_path(folder / "out.txt") as tmp:  # write the temporary file ...
        ...     _ = tmp.write_text("done")
        >>> (folder / "out.txt").read_text()  # ... renamed onto the target once the block ends
        'done'
        >>> shutil.rmtree(folder)
    """
    target = Path(path)
    _check_writable_location(target)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp" + target.suffix, dir=target.parent)
    except OSError as exc:  # unwritable folder, a file where a folder should be, read-only disk ...
        raise PrahvInputError(f"cannot write {target}: {exc.strerror or exc}") from None
    os.close(fd)
    try:
        yield Path(tmp)
        publish(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.remove(tmp)
        raise


def publish(tmp: str | os.PathLike, target: str | os.PathLike) -> Path:
    """Rename a finished temporary file onto `target` with the permissions a plain open() gives.

    Args:
        tmp: the finished file (same filesystem as `target`).
        target: the final path.

    Returns:
        `target` as a `Path`.
    """
    # mkstemp creates 0600 files; give the result the permissions a plain open() would.
    os.chmod(tmp, 0o666 & ~_current_umask())
    os.replace(tmp, target)
    return Path(target)


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write `data` to `path` atomically and return the path."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
    return Path(path)


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write `text` (UTF-8) to `path` atomically and return the path."""
    return atomic_write_bytes(path, text.encode("utf-8"))
