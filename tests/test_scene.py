"""Scene validation: bad input is refused with the field's name and the fix."""

import numpy as np
import pytest

import taichi_fluids as tf
from taichi_fluids import physics

AIR = tf.Fluid("air", density=1.2, viscosity=1.5e-5)
WATER = tf.Fluid("water", density=1000.0, viscosity=1e-6)


def scene(**kw):
    base = dict(
        size=(0.02, 0.03), fluids=[AIR, WATER], fill="air", pairs={("water", "air"): tf.Immiscible(0.072)}
    )
    base.update(kw)
    return tf.Scene(**base)


@pytest.mark.parametrize(
    "kw, message",
    [
        (dict(fill="oil"), r"Scene.fill: unknown fluid 'oil'; the scene's fluids are \['air', 'water'\]"),
        (
            dict(regions=[tf.Region("oil", tf.Circle((0.01, 0.01), 0.002))]),
            r"Scene.regions: unknown fluid 'oil'",
        ),
        (
            dict(
                regions=[
                    tf.Region("water", tf.Circle((0.01, 0.01), 0.003)),
                    tf.Region("water", tf.Box((0.008, 0.008), (0.02, 0.02))),
                ]
            ),
            r"regions\[0\] \('water'\) and regions\[1\] \('water'\) overlap",
        ),
        (
            dict(regions=[tf.Region("water", tf.Circle((0.5, 0.5), 0.003))]),
            r"regions\[0\].*lies outside the domain",
        ),
        (dict(regions=[tf.Region("water", tf.SDF(lambda p: np.ones(p.shape[:-1])))]), r"regions\[0\].*empty"),
        (dict(fluids=[AIR, tf.Fluid("air")]), "repeated names"),
        (dict(size=(0.02, -1.0)), r"Scene.size\[1\]=-1.0 must be positive \(m\)"),
        (dict(size=(0.02,)), r"Scene.size=.*2 or 3 positive lengths"),
        (dict(gravity=(0, 0, -9.81)), r"Scene.gravity=.*needs 2 components"),
        (dict(boundary={"q": "wall"}), r"Scene.boundary: unknown side 'q'"),
        (dict(boundary={"x": "sticky"}), r"Scene.boundary\['x'\]='sticky'; choose one of"),
        (dict(boundary={"x-": "periodic"}), "periodic on one side only"),
        (dict(obstacles=["wedge"]), "Scene.obstacles holds 'wedge'"),
        (dict(pairs={}), r"Scene.pairs lacks \[\('air', 'water'\)\]: say for every pair"),
        (dict(pairs={("air", "oil"): tf.Miscible()}), r"Scene.pairs: unknown fluid 'oil'"),
        (dict(pairs={("air", "water"): 0.07}), r"use Immiscible\(surface_tension=...\)"),
        (dict(pairs={("air", "water"): tf.Miscible(), ("water", "air"): tf.Miscible()}), "twice"),
    ],
)
def test_bad_scenes_are_refused(kw, message):
    with pytest.raises(tf.SceneError, match=message):
        scene(**kw)


def test_bad_fluids_and_shapes():
    with pytest.raises(ValueError, match=r"Fluid 'oil': viscosity=-1.0 must be positive"):
        tf.Fluid("oil", 900.0, -1.0)
    with pytest.raises(ValueError, match="density=0 must be positive"):
        tf.Fluid("oil", 0, 1e-6)
    with pytest.raises(ValueError, match="Box needs lo < hi"):
        tf.Box((0, 0), (0, 1))
    with pytest.raises(ValueError, match="Sphere.radius=.* must be positive"):
        tf.Sphere((0, 0), 0)
    with pytest.raises(ValueError, match="0 < half_angle < 90"):
        tf.Wedge((0, 0), 1.0, 95)
    with pytest.raises(ValueError, match=r"surface_tension=0 must be positive .*use Miscible"):
        tf.Immiscible(0)
    with pytest.raises(ValueError, match="diffusivity=-1 must be ≥ 0"):
        tf.Miscible(-1)


def test_valid_scene_and_plan():
    s = scene(
        regions=[tf.Region("water", tf.Circle((0.01, 0.022), 0.003))],
        obstacles=[tf.Wedge((0.01, 0.01), 0.004, 20)],
        boundary={"x": "periodic"},
        gravity=(0, -9.81),
    )
    assert s.boundary == {"x-": "periodic", "x+": "periodic", "y-": "wall", "y+": "wall"}
    p = physics.plan(s)
    assert (p.dim, p.n_fluids, p.gravity, p.obstacles, p.walls) == (2, 2, True, True, True)
    one = physics.plan(tf.Scene(size=(1, 1), fluids=[WATER], boundary={"x": "periodic", "y": "periodic"}))
    assert one.describe("LBM") == (
        "LBM modelling: single-phase flow; skipped: gravity, obstacles, walls, free surface, initial velocity, phase field; "
        "not in LBM: nothing"
    )


def test_shapes_signed_distance():
    p = np.array([[0.5, 0.4], [0.5, 0.6], [0.5, 0.1], [0.5, 0.3]])
    d = tf.Wedge(tip=(0.5, 0.5), height=0.3, half_angle=30).sdf(p)
    assert np.allclose(d, [-0.05, 0.1, 0.1, -0.1])
    assert np.allclose(
        tf.Box((0, 0, 0), (1, 1, 1)).sdf(np.array([[0.5, 0.5, 0.25], [2, 0.5, 0.5]])), [-0.25, 1.0]
    )
    # a circle in a 3D scene is a cylinder along z
    assert np.allclose(tf.Circle((0, 0), 1).sdf(np.array([[0.0, 2.0, 7.0]])), [1.0])
