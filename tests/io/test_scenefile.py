"""Scene files: the TOML schema gives the Python API's scenes, errors name the key."""

from pathlib import Path

import numpy as np
import pytest

import taichi_fluids as tf
from taichi_fluids.scenefile import SceneFileError, load

SCENES = Path(tf.__file__).parent / "scenes"

LAYERS = """
size = [0.1, 0.2]
fill = "water"
gravity = [0.0, -9.81]
boundary = { x = "periodic", "y+" = "free_slip" }
contact_angles = { oil = 120.0 }

[[fluids]]
name = "water"
density = 1000.0
viscosity = 1e-6

[[fluids]]
name = "oil"
density = 800.0
viscosity = 5e-6

[[fluids]]
name = "ink"
density = 1000.0
viscosity = 1e-6

[[pairs]]
fluids = ["water", "oil"]
immiscible = { surface_tension = 0.03 }

[[pairs]]
fluids = ["water", "ink"]
miscible = { diffusivity = 1e-9 }

[[pairs]]
fluids = ["oil", "ink"]
immiscible = { surface_tension = 0.03 }

[[regions]]
fluid = "oil"
box = { lo = [0.0, 0.15], hi = [0.1, 0.2] }

[[regions]]
fluid = "ink"
circle = { center = [0.05, 0.05], radius = 0.01 }

[[obstacles]]
wedge = { tip = [0.05, 0.1], height = 0.02, half_angle = 20 }

[run]
duration = 1.5
lbm = { resolution = 64 }
"""


def write(tmp_path, text):
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return path


def test_file_equals_the_python_scene(tmp_path):
    """Three fluids with both pair kinds, two shapes as regions, an obstacle,
    boundary sides and a contact angle: equal to the Scene built in Python."""
    scene, run = load(write(tmp_path, LAYERS))
    water, oil, ink = (
        tf.Fluid("water", 1000.0, 1e-6),
        tf.Fluid("oil", 800.0, 5e-6),
        tf.Fluid("ink", 1000.0, 1e-6),
    )
    expected = tf.Scene(
        size=(0.1, 0.2),
        fluids=[water, oil, ink],
        fill="water",
        gravity=(0.0, -9.81),
        pairs={
            ("water", "oil"): tf.Immiscible(0.03),
            ("water", "ink"): tf.Miscible(1e-9),
            ("oil", "ink"): tf.Immiscible(0.03),
        },
        regions=[
            tf.Region("oil", tf.Box((0.0, 0.15), (0.1, 0.2))),
            tf.Region("ink", tf.Circle((0.05, 0.05), 0.01)),
        ],
        obstacles=[tf.Wedge((0.05, 0.1), 0.02, 20)],
        boundary={"x": "periodic", "y+": "free_slip"},
        contact_angles={"oil": 120.0},
    )
    assert scene == expected
    assert run == {"duration": 1.5, "lbm": {"resolution": 64}}


@pytest.mark.parametrize(
    "edit, message",
    [
        (
            ("density = 800.0", "densty = 800.0"),
            r"fluids\[1\]\.densty: unknown key; fluids\[1\] takes name, density, viscosity",
        ),
        (
            ('fluid = "ink"', 'fluid = "inc"'),
            r"unknown fluid 'inc'; the scene's fluids are \['water', 'oil', 'ink'\]",
        ),
        (("size = [0.1, 0.2]", ""), r"size: missing; every scene needs a size"),
        (
            (
                'immiscible = { surface_tension = 0.03 }\n\n[[pairs]]\nfluids = ["water", "ink"]',
                'immiscible = { surface_tension = -0.03 }\n\n[[pairs]]\nfluids = ["water", "ink"]',
            ),
            r"pairs\[0\]\.immiscible: Immiscible\.surface_tension=-0\.03 must be positive",
        ),
        (
            ("circle = { center", "sphere = { center = [0.0, 0.0], radius = 0.1 }\ncircle = { center"),
            r"regions\[1\]: give exactly one shape: box, sphere, circle, wedge",
        ),
        (
            ("half_angle = 20", "half_angle = 20, tilt = 3"),
            r"obstacles\[0\]\.wedge\.tilt: unknown key; obstacles\[0\]\.wedge takes tip, height, half_angle, direction",
        ),
        (
            ("gravity = [0.0, -9.81]", "gravity = [0.0, -9.81]\nvelocity = [1.0]"),
            r"velocity: a uniform initial velocity, 2 numbers in m/s",
        ),
        (
            ("[run]\nduration = 1.5", "[run]\nduration = 1.5\nsteps = 3"),
            r"run\.steps: unknown key; run takes duration, lbm, sph",
        ),
        (('fill = "water"', "fill = water"), r"not valid TOML \(.*line 3"),
    ],
)
def test_errors_name_the_key_and_the_fix(tmp_path, edit, message):
    old, new = edit
    assert old in LAYERS
    with pytest.raises(SceneFileError, match=message) as e:
        load(write(tmp_path, LAYERS.replace(old, new, 1)))
    assert str(e.value).startswith(str(tmp_path / "scene.toml"))


def test_missing_file_is_named(tmp_path):
    with pytest.raises(SceneFileError, match=r"nope\.toml: no such scene file"):
        load(tmp_path / "nope.toml")


@pytest.mark.parametrize("path", sorted(SCENES.glob("*.toml")), ids=lambda p: p.stem)
def test_every_scene_file_builds_its_solvers(path):
    """Each file under scenes/ loads, names a duration, and builds a solver for each
    method its [run] table configures; a uniform velocity is set everywhere."""
    scene, run = load(path)
    assert run["duration"] > 0 and {"lbm", "sph"} & set(run)
    if "lbm" in run:
        sim = tf.simulate(scene, verbose=False, **run["lbm"])
        assert sim.shape[0] == run["lbm"]["resolution"]
    if "sph" in run:
        sim = tf.simulate(scene, method="sph", verbose=False, **run["sph"])
        assert abs(sim.spacing / run["sph"]["spacing"] - 1) < 0.01 and sim.n_fluid > 100
    if scene.velocity is not None:
        p = np.random.default_rng(0).uniform(0, 1, (5, scene.dim))
        assert (scene.velocity(p) == scene.velocity(p[:1])).all() and scene.velocity(p).any()
