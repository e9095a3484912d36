"""What is at a sweep's checkpoint path ``<out>.partial``, and how to clear it.

A resumable sweep keeps ``<out>.partial/manifest.json`` and ``chunk_NNNNN.npz`` files. Anything
else found there -- a stray *file* named ``<out>.partial``, a folder without a manifest, a
manifest that is not valid JSON or not a prahv manifest, a manifest of other inputs, a manifest
written by other code, foreign files -- is *stale state*: it cannot be resumed, and the advice
"rerun the same command to resume" would loop. `inspect_checkpoint` classifies the path;
`refuse_stale` turns every state but "absent" and "resumable" into one line that says what was
found and what to do; `clear_checkpoint` removes any of them (``--force``), a file or a folder alike.

Other code: a manifest records the code's fingerprint under `SOURCE_KEY`
(`prahv_jax._source_fingerprint.source_fingerprint`); chunks written by another source or library
version are never resumed (state ``other_code``), since joining them to this code's would give a
file that no code computes. A manifest without the key predates it and counts as other code.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
from pathlib import Path
from typing import Literal, NamedTuple

from ._errors import PrahvInputError

CHUNK_PATTERN = re.compile(r"^chunk_\d{5}\.npz$")
"""Names of checkpoint chunk files."""

MANIFEST = "manifest.json"
"""Name of the checkpoint manifest."""

STREAM = "stream.nc.tmp"
"""The NetCDF file being streamed (renamed onto the output when the sweep completes)."""

SOURCE_KEY = "source_fingerprint"
"""Manifest field holding the code's fingerprint of the chunks' writer."""

State = Literal["absent", "resumable", "not_a_folder", "no_manifest", "corrupt_manifest", "other_inputs", "other_code",
                "foreign_files"]


class CheckpointState(NamedTuple):
    """What `inspect_checkpoint` found.

    Attributes:
        state: one of ``absent``, ``resumable``, ``not_a_folder``, ``no_manifest``,
            ``corrupt_manifest``, ``other_inputs``, ``other_code``, ``foreign_files``.
        path: the checkpoint path.
        detail: a short description of what was found.
        chunks: chunk files present (resumable state only).
    """

    state: State
    path: Path
    detail: str = ""
    chunks: int = 0


def partial_path(out: str | os.PathLike) -> Path:
    """The checkpoint path ``<out>.partial`` of an output file."""
    p = Path(out)
    return p.with_name(p.name + ".partial")


def inspect_checkpoint(folder: str | os.PathLike, manifest: dict | None) -> CheckpointState:
    """Classify what lies at a checkpoint path.

    Args:
        folder: the checkpoint path (``<out>.partial``).
        manifest: the manifest this sweep would write (None: only check the structure).

    Returns:
        The `CheckpointState`.
    """
    p = Path(folder)
    if not p.exists() and not p.is_symlink():
        return CheckpointState("absent", p)
    if not p.is_dir():
        return CheckpointState("not_a_folder", p, "a file (not a checkpoint folder) is in the way")
    try:
        names = sorted(os.listdir(p))
    except OSError as exc:
        return CheckpointState("corrupt_manifest", p, f"the folder cannot be read ({exc.strerror or exc})")
    foreign = [n for n in names if n not in (MANIFEST, STREAM) and not CHUNK_PATTERN.match(n) and not n.startswith(".")]
    foreign += [n for n in names if CHUNK_PATTERN.match(n) and not (p / n).is_file()]  # e.g. a folder named like a chunk
    if MANIFEST not in names:
        what = f"no {MANIFEST}" + (f" (it holds {', '.join(foreign[:3])}{'...' if len(foreign) > 3 else ''})" if foreign else "")
        return CheckpointState("no_manifest", p, what)
    try:
        old = json.loads((p / MANIFEST).read_text())
        if not isinstance(old, dict) or "format" not in old or "grid" not in old:
            raise ValueError("not a prahv checkpoint manifest")
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        return CheckpointState("corrupt_manifest", p, f"{MANIFEST} is damaged ({type(exc).__name__})")
    if foreign:
        return CheckpointState("foreign_files", p, f"files that are not checkpoint chunks: {', '.join(foreign[:3])}")
    if manifest is not None and SOURCE_KEY in manifest and old.get(SOURCE_KEY) != manifest[SOURCE_KEY]:
        return CheckpointState("other_code", p, "a checkpoint written by other prahv_jax code: another source or library version")
    if manifest is not None and old != manifest:
        return CheckpointState("other_inputs", p, "a checkpoint of a sweep with other inputs")
    chunks = sum(1 for n in names if CHUNK_PATTERN.match(n))
    return CheckpointState("resumable", p, f"{chunks} chunk(s) written", chunks)


_ADVICE = {
    "not_a_folder": "it is not a checkpoint and cannot be resumed",
    "no_manifest": "it is not a complete checkpoint and cannot be resumed",
    "corrupt_manifest": "it cannot be resumed",
    "foreign_files": "it was changed by hand and cannot be resumed safely",
    "other_inputs": "rerun that command to resume it",
    "other_code": "its chunks cannot be mixed with this code's results",
}


def refuse_stale(state: CheckpointState) -> None:
    """Raise one line for a checkpoint that this sweep cannot resume (no-op otherwise).

    Raises:
        PrahvInputError: the state is neither ``absent`` nor ``resumable``.
    """
    if state.state in ("absent", "resumable"):
        return
    raise PrahvInputError(
        f"{state.path} holds stale sweep state ({state.detail}); {_ADVICE[state.state]}. "
        "Delete it or pass --force (force=True) to clear it and start over"
    )


def clear_checkpoint(folder: str | os.PathLike) -> None:
    """Remove whatever lies at a checkpoint path (a folder tree, a file or a link).

    Raises:
        PrahvInputError: it cannot be removed (permissions).
    """
    p = Path(folder)
    try:
        if p.is_symlink() or p.is_file():
            p.unlink()
        elif p.is_dir():
            shutil.rmtree(p)
        else:
            with contextlib.suppress(FileNotFoundError):
                p.unlink()
    except OSError as exc:
        raise PrahvInputError(f"cannot clear stale sweep state at {p}: {exc.strerror or exc}") from None


def prepare_checkpoint(folder: str | os.PathLike, manifest: dict | None, *, force: bool) -> CheckpointState:
    """Check the checkpoint path before a sweep: clear it with `force`, refuse stale state otherwise.

    Args:
        folder: the checkpoint path.
        manifest: the manifest this sweep would write (None: structure only).
        force: clear anything but a resumable checkpoint of the same inputs.

    Returns:
        The state after the call (``absent`` or ``resumable``).
    """
    state = inspect_checkpoint(folder, manifest)
    if state.state in ("absent", "resumable"):
        return state
    if force:
        clear_checkpoint(folder)
        return CheckpointState("absent", Path(folder))
    refuse_stale(state)
    return state
