"""Checkpoints: a solver's ``state()`` and what built it, in one .npz file written
atomically (a temporary file beside it, flushed, then renamed over it), so that
an interrupted write never leaves a broken checkpoint behind."""

import json
import os
from pathlib import Path

import numpy as np


def save(path, sim, meta):
    """Write ``sim.state()`` and the JSON-able ``meta`` to ``path``; returns the path."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        np.savez(fh, meta=json.dumps(meta), **sim.state())
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return path


def load(path):
    """The state (for ``sim.restore``) and the meta of a checkpoint."""
    with np.load(path) as z:
        state = {k: (z[k].item() if z[k].ndim == 0 else z[k]) for k in z.files if k != "meta"}
        return state, json.loads(str(z["meta"]))
