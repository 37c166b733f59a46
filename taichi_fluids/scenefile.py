"""Scenes as TOML files, with the keys of the Python API (``Scene``, ``Fluid``,
the pair kinds and the shapes), read with Python's tomllib:

    size = [0.016, 0.024]                 # metres
    fill = "light"
    gravity = [0.0, -9.81]
    velocity = [0.0, 0.0]                 # m/s, uniform at the start (optional)
    boundary = { y = "wall" }             # axis or side -> periodic, wall, free_slip
    contact_angles = { drop = 60.0 }

    [[fluids]]
    name = "drop"
    density = 1000.0                      # kg/m³
    viscosity = 1e-5                      # m²/s

    [[pairs]]
    fluids = ["drop", "light"]
    immiscible = { surface_tension = 0.072 }     # or miscible = { diffusivity = 1e-9 }

    [[regions]]
    fluid = "drop"
    sphere = { center = [0.008, 0.02], radius = 0.0025 }   # box, sphere (circle), wedge

    [[obstacles]]
    wedge = { tip = [0.008, 0.0084], height = 0.0096, half_angle = 15 }

    [run]                                 # optional: what ``taichi-fluids run`` does
    duration = 0.09                       # simulated seconds
    lbm = { resolution = 128 }            # keyword arguments of simulate(method=...)
    sph = { spacing = 3.3e-4 }

Every error names the file, the key and the fix. The demos' scenes ship with the
package (``builtin``, ``BUILTIN``): ``load("drop_split")`` reads one by name.
"""

import json
import sys
from importlib import resources
from pathlib import Path

import numpy as np

from .errors import SceneError
from .scene import Fluid, Immiscible, Miscible, Region, Scene
from .shapes import Box, Sphere, Wedge

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

SHAPES = {"box": Box, "sphere": Sphere, "circle": Sphere, "wedge": Wedge}
KINDS = {"immiscible": Immiscible, "miscible": Miscible}
TOP = (
    "size",
    "fluids",
    "pairs",
    "fill",
    "regions",
    "obstacles",
    "boundary",
    "gravity",
    "velocity",
    "contact_angles",
    "run",
)
RUN = ("duration", "lbm", "sph")
BUILTIN = ("drop_split", "ink", "obstacle_flow", "puddle", "separation")


class Uniform:
    """The initial velocity field of a scene file: one vector everywhere."""

    def __init__(self, velocity):
        self.velocity = np.array(velocity, dtype=np.float64)

    def __call__(self, points):
        return np.zeros_like(points) + self.velocity


class SceneFileError(SceneError):
    """A scene file that cannot be read: the message names the file, key and fix."""


def builtin(name):
    """The path of the scene file ``name`` (without .toml) shipped in the package."""
    path = resources.files(__package__) / "scenes" / f"{name}.toml"
    if not path.is_file():
        raise SceneFileError(f"{name}: no such scene file, nor a scene of the package ({', '.join(BUILTIN)})")
    return Path(str(path))


def _resolve(path):
    """A scene file's path: ``path`` itself, or the package scene of that bare name."""
    path = Path(path)
    if not path.exists() and path.suffix == "" and path.parent == Path("."):
        return builtin(path.name)
    return path


def text(path):
    """The text of a scene file (or of a package scene named without .toml)."""
    path = _resolve(path)
    try:
        return path.read_text()
    except FileNotFoundError:
        raise SceneFileError(f"{path}: no such scene file") from None


def _document(path):
    path = _resolve(path)
    try:
        return path, tomllib.loads(text(path))
    except tomllib.TOMLDecodeError as e:
        raise SceneFileError(f"{path}: not valid TOML ({e})") from None


def load(path):
    """The Scene of a TOML file (or of a package scene named without .toml: ``builtin``)
    and its ``[run]`` table (a dict, empty when absent)."""
    path, data = _document(path)
    return parse(data, str(path))


def content(path):
    """What a scene file says about its scene, as JSON-able data: its parsed keys
    without ``[run]``, so that comments, layout, key order and run settings do not
    make it another scene."""
    _, data = _document(path)
    data.pop("run", None)
    return json.loads(json.dumps(data, sort_keys=True, default=str))


def parse(data, source="scene"):
    """``load`` for an already parsed TOML document (a dict)."""

    def fail(key, message):
        raise SceneFileError(f"{source}: {key}: {message}")

    _known(data, TOP, "the top level", fail)
    for key in ("size", "fluids"):
        if key not in data:
            fail(key, "missing; every scene needs a size (metres) and its fluids")
    fluids = [
        _build(Fluid, entry, f"fluids[{k}]", fail, ("name", "density", "viscosity"))
        for k, entry in enumerate(_tables(data["fluids"], "fluids", fail))
    ]
    pairs = {}
    for k, entry in enumerate(_tables(data.get("pairs", []), "pairs", fail)):
        key = f"pairs[{k}]"
        _known(entry, ("fluids",) + tuple(KINDS), key, fail)
        names = entry.get("fluids")
        if not (isinstance(names, list) and len(names) == 2 and all(isinstance(n, str) for n in names)):
            fail(f"{key}.fluids", 'give the two fluid names, e.g. fluids = ["drop", "light"]')
        kind = [k for k in KINDS if k in entry]
        if len(kind) != 1:
            fail(
                key,
                "give exactly one of immiscible = { surface_tension = ... } or "
                "miscible = { diffusivity = ... }",
            )
        pairs[tuple(names)] = _build(KINDS[kind[0]], entry[kind[0]], f"{key}.{kind[0]}", fail)
    regions = []
    for k, entry in enumerate(_tables(data.get("regions", []), "regions", fail)):
        key = f"regions[{k}]"
        _known(entry, ("fluid",) + tuple(SHAPES), key, fail)
        if not isinstance(entry.get("fluid"), str):
            fail(f"{key}.fluid", 'name the fluid that fills the shape, e.g. fluid = "drop"')
        regions.append(Region(entry["fluid"], _shape(entry, key, fail)))
    obstacles = [
        _shape(entry, f"obstacles[{k}]", fail)
        for k, entry in enumerate(_tables(data.get("obstacles", []), "obstacles", fail))
    ]
    for key in ("boundary", "contact_angles"):
        if not isinstance(data.get(key, {}), dict):
            fail(
                key,
                f"a table, e.g. {key} = "
                + ('{ x = "periodic" }' if key == "boundary" else "{ drop = 60.0 }"),
            )
    velocity = data.get("velocity")
    if velocity is not None:
        if not (
            isinstance(velocity, list)
            and all(isinstance(v, (int, float)) for v in velocity)
            and len(velocity) == len(data["size"])
        ):
            fail("velocity", f"a uniform initial velocity, {len(data['size'])} numbers in m/s")
        velocity = Uniform(velocity)
    run = data.get("run", {})
    if not isinstance(run, dict):
        fail("run", "a table, e.g. [run] duration = 0.1")
    _known(run, RUN, "run", fail)
    for method in ("lbm", "sph"):
        if not isinstance(run.get(method, {}), dict):
            fail(
                f"run.{method}",
                f"a table of simulate() options, e.g. {method} = "
                + ("{ resolution = 128 }" if method == "lbm" else "{ spacing = 1e-4 }"),
            )
    try:
        scene = Scene(
            size=data["size"],
            fluids=fluids,
            pairs=pairs,
            fill=data.get("fill"),
            regions=regions,
            obstacles=obstacles,
            boundary=data.get("boundary", {}),
            gravity=data.get("gravity"),
            velocity=velocity,
            contact_angles=data.get("contact_angles", {}),
        )
    except (ValueError, TypeError) as e:
        raise SceneFileError(f"{source}: {e}") from None
    return scene, run


def _tables(value, key, fail):
    if not (isinstance(value, list) and all(isinstance(v, dict) for v in value)):
        fail(key, f"a list of tables: write each as [[{key}]]")
    return value


def _known(entry, allowed, where, fail):
    for key in entry:
        if key not in allowed:
            fail(
                f"{where}.{key}" if where != "the top level" else key,
                f"unknown key; {where} takes {', '.join(allowed)}",
            )


def _shape(entry, key, fail):
    names = [k for k in entry if k in SHAPES]
    if len(names) != 1:
        fail(
            key,
            f"give exactly one shape: {', '.join(SHAPES)}, e.g. "
            "sphere = { center = [0.5, 0.5], radius = 0.1 }",
        )
    cls = SHAPES[names[0]]
    return _build(cls, entry[names[0]], f"{key}.{names[0]}", fail)


def _build(cls, entry, key, fail, allowed=None):
    """cls(**entry), unknown keys and invalid values reported against ``key``."""
    if not isinstance(entry, dict):
        fail(key, f"a table of {cls.__name__}'s arguments")
    fields = allowed or tuple(cls.__dataclass_fields__)
    _known(entry, fields, key, fail)
    try:
        return cls(**entry)
    except (ValueError, TypeError) as e:
        fail(key, str(e))
