"""Headless snapshots: colour-mapped PNG images of 2D fields and of the
mid-plane slice of 3D ones (``render3d`` draws 3D views), and ``animate`` to
join them into a GIF or MP4.

GGUI (Taichi's Vulkan renderer, offscreen) writes the image when a Vulkan
device exists; otherwise Taichi's own image writer does, and one line says why
GGUI was not used. Images use x to the right and y up.
"""

import atexit
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Optional, Sequence, Union

import numpy as np
import taichi as ti

from . import runtime

if TYPE_CHECKING:
    from .simulation import Simulation

PathLike = Union[str, Path]

# Colour maps as control points (value in [0, 1] -> RGB), interpolated linearly.
COLORMAPS = {
    "viridis": (
        (0.0, (0.267, 0.005, 0.329)),
        (0.25, (0.229, 0.322, 0.546)),
        (0.5, (0.128, 0.567, 0.551)),
        (0.75, (0.369, 0.789, 0.383)),
        (1.0, (0.993, 0.906, 0.144)),
    ),
    "coolwarm": ((0.0, (0.230, 0.299, 0.754)), (0.5, (0.865, 0.865, 0.865)), (1.0, (0.706, 0.016, 0.150))),
    "gray": ((0.0, (0.0, 0.0, 0.0)), (1.0, (1.0, 1.0, 1.0))),
}
SOLID_COLOR = (0.35, 0.35, 0.35)
# one colour per fluid, in the scene's order: the first is the fill's backdrop-like pale tone
FLUID_COLORS = (
    (0.93, 0.95, 0.98),
    (0.10, 0.35, 0.80),
    (0.85, 0.55, 0.10),
    (0.20, 0.65, 0.30),
    (0.70, 0.15, 0.25),
)
MIN_PIXELS = 384

_ggui = {"error": None, "window": None, "size": None}


def fluid_colors(scene):
    """One colour per fluid in the scene's order: the fill the pale first of
    FLUID_COLORS, the others the next ones."""
    others = iter(FLUID_COLORS[1:])
    return [FLUID_COLORS[0] if f.name == scene.fill else next(others) for f in scene.fluids]


def colorize(values, cmap="viridis", vmin=None, vmax=None, mask=None):
    """Map a 2D array to RGB floats in [0, 1]; ``mask`` cells get the solid colour."""
    v = np.asarray(values, dtype=np.float64)
    if cmap not in COLORMAPS:
        raise ValueError(f"cmap={cmap!r} is unknown; choose one of {sorted(COLORMAPS)}")
    shown = v[~mask] if mask is not None and (~mask).any() else v
    finite = shown[np.isfinite(shown)]
    lo = float(finite.min()) if vmin is None and finite.size else (vmin or 0.0)
    hi = float(finite.max()) if vmax is None and finite.size else (vmax if vmax is not None else 1.0)
    t = np.clip((v - lo) / (hi - lo), 0.0, 1.0) if hi > lo else np.full(v.shape, 0.5)
    t = np.nan_to_num(t, nan=0.0)
    stops = COLORMAPS[cmap]
    xs = [s[0] for s in stops]
    rgb = np.stack([np.interp(t, xs, [s[1][k] for s in stops]) for k in range(3)], axis=-1)
    if mask is not None:
        rgb[mask] = SOLID_COLOR
    return rgb.astype(np.float32)


def mix(concentrations, colors=None, mask=None):
    """RGB of several fluids: Σ_k clip(c_k) colour_k, renormalised; ``mask`` cells grey.
    ``concentrations`` is a list of 2D arrays in the scene's fluid order."""
    colors = colors or FLUID_COLORS[: len(concentrations)]
    c = np.clip(np.stack([np.asarray(k, np.float64) for k in concentrations], -1), 0, 1)
    c /= np.maximum(c.sum(-1, keepdims=True), 1e-12)
    rgb = c @ np.array(colors, np.float64)
    if mask is not None:
        rgb[mask] = SOLID_COLOR
    return rgb.astype(np.float32)


def fluids_snapshot(
    concentrations: Sequence[np.ndarray],
    path: PathLike,
    mask: Optional[np.ndarray] = None,
    scale: Optional[int] = None,
    colors: Optional[Sequence] = None,
    backend: str = "auto",
) -> str:
    """PNG of the fluids in distinct colours (mid-plane z slice in 3D); returns the writer."""
    layers = [mid_slice(c) for c in concentrations]
    m = None if mask is None else mid_slice(mask).astype(bool)
    return write_png(_upscale(mix(layers, colors, m), scale), path, backend)


def _upscale(rgb, scale=None):
    """Repeat each cell into scale × scale pixels (default: at least MIN_PIXELS along
    the longer side)."""
    if scale is None:
        scale = max(1, -(-MIN_PIXELS // max(rgb.shape[:2])))
    return np.repeat(np.repeat(rgb, scale, axis=0), scale, axis=1)


def mid_slice(values, axis=2):
    """The middle plane of a 3D array across ``axis`` (2D arrays pass through)."""
    values = np.asarray(values)
    if values.ndim == 2:
        return values
    return np.take(values, values.shape[axis] // 2, axis=axis)


def write_png(rgb: np.ndarray, path: PathLike, backend: str = "auto") -> str:
    """Write an RGB float image indexed [x, y]; return the writer used ('ggui' or
    'builtin'). ``backend='ggui'`` insists on GGUI and raises where it is missing."""
    if backend not in ("auto", "ggui", "builtin"):
        raise ValueError(f"backend={backend!r}: choose 'auto', 'ggui' or 'builtin'")
    runtime.require()
    rgb = np.ascontiguousarray(rgb, dtype=np.float32)
    if backend != "builtin" and _ggui["error"] is None:
        try:
            window = ggui_window(rgb.shape[:2])
            window.get_canvas().set_image(rgb)
            window.save_image(str(path))
            return "ggui"
        except Exception as e:  # no Vulkan device, or GGUI not built in
            _unavailable(e)
    if backend == "ggui":
        raise RuntimeError(f"GGUI is unavailable here: {_ggui['error']}")
    ti.tools.imwrite(rgb, str(path))
    return "builtin"


def _unavailable(error):
    """Remember why GGUI failed and say once what is used instead."""
    _ggui["error"] = f"{type(error).__name__}: {str(error).splitlines()[0] if str(error) else ''}"
    print(
        f"taichi_fluids: GGUI snapshots unavailable ({_ggui['error']}); using the built-in "
        "PNG writer, and ray-marched isosurfaces for 3D views"
    )


def ggui_unavailable():
    """Why GGUI cannot render offscreen on this machine (tried once), or None."""
    if _ggui["error"] is None and _ggui["window"] is None:
        try:
            ggui_window((8, 8))
        except Exception as e:
            _unavailable(e)
    return _ggui["error"]


def ggui_window(size):
    """The one offscreen GGUI window, of ``size`` (width, height) pixels, remade when
    the size changes (GGUI crashes at exit with two windows alive)."""
    size = tuple(int(s) for s in size)
    if _ggui["size"] != size:
        _close_window()
        _ggui["window"] = ti.ui.Window("taichi_fluids", size, show_window=False)
        _ggui["size"] = size
        atexit.register(_close_window)
    return _ggui["window"]


def _close_window():
    """Destroy the GGUI window from a folder of our own: ImGui writes its imgui.ini
    into the working directory when a window goes, and the user's is not ours to fill."""
    if _ggui["window"] is None:
        return
    here = os.getcwd()
    os.chdir(_ggui.setdefault("folder", tempfile.mkdtemp(prefix="taichi_fluids_ggui_")))
    try:
        _ggui["window"].destroy()
    finally:
        os.chdir(here)
    _ggui["window"], _ggui["size"] = None, None


def snapshot(
    values: np.ndarray,
    path: PathLike,
    cmap: str = "viridis",
    vmin: Optional[float] = None,
    vmax: Optional[float] = None,
    mask: Optional[np.ndarray] = None,
    scale: Optional[int] = None,
    backend: str = "auto",
) -> str:
    """Colour-map a 2D field (or the mid-plane z slice of a 3D one) into a PNG.

    ``scale`` repeats cells into pixels (default: at least MIN_PIXELS along the
    longer side). Returns the writer used.
    """
    v = mid_slice(values)
    m = None if mask is None else mid_slice(mask).astype(bool)
    return write_png(_upscale(colorize(v, cmap, vmin, vmax, m), scale), path, backend)


QUANTITIES = ("speed", "vorticity", "density", "pressure", "ux", "uy", "uz")


def overview(sim: "Simulation", folder: PathLike, tag: str, fields: Optional[dict] = None, **options) -> Path:
    """The picture of a run's state in ``folder``: ``speed_<tag>.png`` for one fluid on
    the lattice, else ``fluids_<tag>.png``, each fluid in its colour (its concentration,
    or its share of the particles: ``analysis.fluid_fractions``); the z mid-plane in 3D.
    ``options`` (``scale``, ``backend``) go to the writer; returns the path."""
    from .analysis import fluid_fractions

    f = sim.fields() if fields is None else fields
    Path(folder).mkdir(parents=True, exist_ok=True)
    if len(sim.scene.fluids) == 1 and "position" not in f:
        path = Path(folder) / f"speed_{tag}.png"
        snapshot(quantity(f, "speed"), path, mask=f["solid"], **options)
        return path
    c, solid = fluid_fractions(sim, f)
    path = Path(folder) / f"fluids_{tag}.png"
    fluids_snapshot(c, path, mask=solid, colors=fluid_colors(sim.scene), **options)
    return path


def quantity(fields: dict, name: str) -> np.ndarray:
    """A scalar picture of a solver's fields, one of QUANTITIES; 'vorticity' is
    ∂u_y/∂x - ∂u_x/∂y per cell (the z component in 3D)."""
    u = fields["velocity"]
    if name == "speed":
        return np.sqrt((u**2).sum(-1))
    if name == "vorticity":
        return np.gradient(u[..., 1], axis=0) - np.gradient(u[..., 0], axis=1)
    if name in ("density", "pressure"):
        return fields[name]
    if name in ("ux", "uy", "uz"):
        return u[..., "xyz".index(name[1])]
    raise ValueError(f"quantity {name!r} is unknown; choose one of {QUANTITIES}")


def animate(frames: Sequence[PathLike], path: PathLike, fps: int = 10) -> Optional[Path]:
    """Join PNG ``frames`` (in order) into an animation at ``path``: GIF, or MP4 with
    imageio's ffmpeg plugin. Needs imageio (``pip install -e ".[export]"``); without
    it, says so and returns None, the frames staying as they are. Returns the path."""
    try:
        import imageio.v3 as iio
    except ImportError:
        print(
            "taichi_fluids: imageio is not installed; the frames stay as PNG files "
            "(pip install imageio to join them)"
        )
        return None
    frames = [iio.imread(str(f))[..., :3] for f in frames]
    if not frames:
        raise ValueError("animate: no frames given")
    shape = frames[0].shape
    if any(f.shape != shape for f in frames):
        raise ValueError(
            f"animate: frames differ in size ({sorted({f.shape for f in frames})}); "
            "write them from one solver and resolution"
        )
    options = {"duration": 1000 / fps, "loop": 0} if str(path).endswith(".gif") else {"fps": fps}
    iio.imwrite(str(path), np.stack(frames), **options)
    return path
