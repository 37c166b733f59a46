"""The memory a run takes, checked before any field is allocated: each solver counts
the bytes per cell or particle of the fields it will allocate (``field_bytes``)
and of its set-up arrays on the host, and ``check`` refuses a run that would not fit
in the backend's memory, naming the largest resolution (or finest spacing) that
does. The backend's memory is the GPU's free memory on CUDA (from ``nvidia-smi``) and
the host's available memory otherwise (CPU, and Vulkan or Metal, whose device
memory Taichi does not report)."""

import os
import shutil
import subprocess

from . import runtime
from .errors import SceneError

USABLE = 0.8  # of the memory: the rest is Taichi's, the compiler's and the output's
MARGIN = 0.9  # of the points named as fitting: the walls' layers and whole cells do not scale


def _host():
    """The host's available memory in bytes (MemAvailable on Linux, the physical
    memory elsewhere), or None."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        return None


def _gpu():
    """The first GPU's free memory in bytes from ``nvidia-smi``, or None."""
    smi = shutil.which("nvidia-smi")
    if smi is None:
        return None
    try:
        r = subprocess.run(
            [smi, "--query-gpu=memory.free", "--format=csv,noheader,nounits"],
            capture_output=True,
            text=True,
            timeout=20,
        )
        return int(r.stdout.split()[0]) * 2**20 if r.returncode == 0 else None
    except (OSError, subprocess.SubprocessError, ValueError, IndexError):
        return None


def available():
    """{place: bytes} of the memory a run draws on: ``"host"`` always, ``"device"``
    (the GPU's) on CUDA; a place whose size is unknown is left out."""
    places = {"host": _host(), "device": _gpu() if runtime.arch() == "cuda" else None}
    return {place: size for place, size in places.items() if size is not None}


def check(points, noun, field_bytes, host_bytes, fits):
    """Refuse ``points`` ``noun`` (cells, particles) of ``field_bytes`` each in the
    backend's fields and ``host_bytes`` each in set-up arrays on the host past USABLE
    of ``available()`` (on CUDA the fields are the device's, elsewhere the host's);
    ``fits(share)`` names the setting for a run of ``share`` times the points (e.g.
    "resolution=2048"). Returns the bytes planned per place."""
    if runtime.arch() == "cuda":
        need = {"device": points * field_bytes, "host": points * host_bytes}
    else:
        need = {"host": points * (field_bytes + host_bytes)}
    for place, size in available().items():
        if place in need and need[place] > USABLE * size:
            share = MARGIN * USABLE * size / need[place]
            name = "the GPU's free memory" if place == "device" else "the host's available memory"
            raise SceneError(
                f"{points:,} {noun} need about {need[place] / 1e9:.3g} GB, more than "
                f"{USABLE:.0%} of {name} ({size / 1e9:.3g} GB): about {fits(share)} fits"
            )
    return need
