"""Checkpoints: a solver's ``state()`` and what built it, in one .npz file written
atomically (a temporary file beside it, flushed, then renamed over it). The one it
replaces is kept as ``previous(path)``, so that a checkpoint damaged after it was
written still leaves a good one to resume from."""

import json
import os
from pathlib import Path

import numpy as np

from .errors import SceneError


class DamagedCheckpoint(SceneError):
    """A checkpoint that cannot be read back: truncated, altered or not a checkpoint."""


def previous(path):
    """Where ``save`` keeps the checkpoint that ``path`` replaced."""
    path = Path(path)
    return path.with_name(path.stem + ".previous" + path.suffix)


def _temporary(path):
    return path.with_name(path.name + ".tmp")


def save(path, sim, meta):
    """Write ``sim.state()`` and the JSON-able ``meta`` to ``path``, the checkpoint
    it replaces kept as ``previous(path)``; returns the path."""
    path = Path(path)
    tmp = _temporary(path)
    with open(tmp, "wb") as fh:
        np.savez(fh, meta=json.dumps(meta), **sim.state())
        fh.flush()
        os.fsync(fh.fileno())
    if path.exists():
        os.replace(path, previous(path))
    os.replace(tmp, path)
    return path


def clean(path):
    """Remove the temporary file a write of ``path`` interrupted by a kill left;
    True where there was one."""
    tmp = _temporary(Path(path))
    if tmp.exists():
        tmp.unlink()
        return True
    return False


def load(path):
    """The state (for ``sim.restore``) and the meta of a checkpoint; DamagedCheckpoint
    where it cannot be read back whole (the CRC of every array is checked): whatever
    the zip and npy readers raise on a file that is there is the file's damage."""
    try:
        with np.load(path) as z:
            state = {k: (z[k].item() if z[k].ndim == 0 else z[k]) for k in z.files if k != "meta"}
            return state, json.loads(str(z["meta"]))
    except FileNotFoundError:
        raise
    except Exception as e:
        raise DamagedCheckpoint(f"{path} is damaged ({type(e).__name__}: {e})") from None


def latest(path):
    """``load`` of ``path``, or of ``previous(path)`` where ``path`` is missing or
    damaged: (state, meta, the file read, why ``path`` was passed over or None)."""
    path = Path(path)
    try:
        return (*load(path), path, None)
    except (FileNotFoundError, DamagedCheckpoint) as e:
        why = f"{path} is missing" if isinstance(e, FileNotFoundError) else str(e)
        if not previous(path).exists():
            if isinstance(e, FileNotFoundError):
                raise
            raise DamagedCheckpoint(f"{why}, and there is no previous checkpoint") from None
        try:
            return (*load(previous(path)), previous(path), why)
        except DamagedCheckpoint as e2:
            raise DamagedCheckpoint(f"{why}, and so is the previous one ({e2})") from None
