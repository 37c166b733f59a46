"""Bad input is refused before any compute with the project's error type
(``taichi_fluids.SceneError``), its message naming the field, the value and a fix;
the CLI answers it in one line with a non-zero exit, never a traceback."""

import math
import re

import pytest
from helpers import declared_fields

import taichi_fluids as tf
from taichi_fluids import cli

WATER = tf.Fluid("water", 1000.0, 1e-6)
SCENE_FILE = """size = [0.01, 0.01]
[[fluids]]
name = "water"
density = {density}
viscosity = 1e-6
[run]
duration = 0.0002
lbm = {{ resolution = 16{option} }}
"""


@pytest.mark.parametrize(
    "build, message",
    [
        (lambda: tf.Fluid("a", math.inf), r"Fluid 'a': density=inf must be a finite number \(kg/m³"),
        (lambda: tf.Fluid("a", "1000"), r"density='1000' must be a number .*, not a str"),
        (lambda: tf.Fluid("a", 1000.0, math.nan), r"viscosity=nan must be a finite number"),
        (lambda: tf.Immiscible(math.inf), r"surface_tension=inf must be a finite number"),
        (lambda: tf.Fluid("a", 1e300), r"density=1e\+300 is past any physical value: at most 100000"),
        (lambda: tf.Miscible(10.0), r"diffusivity=10.0 is past any physical value: at most 1 in"),
        (lambda: tf.Immiscible(1e-300), r"surface_tension=1e-300 N/m is below 1e-12 N/m"),
        (lambda: tf.Fluid("a", 1000.0, 1e-300), r"viscosity=1e-300 m²/s is below 1e-09 m²/s"),
        (lambda: tf.Scene(size=(1e-300, 1.0), fluids=[WATER]), r"size\[0\]=1e-300 m is below 1e-07 m"),
        (
            lambda: tf.Scene(size=(1.0, 1.0), fluids=[WATER, tf.Fluid("gas", 1e-300)]),
            r"'water' is 1e\+303 times as dense as 'gas'; neither method goes past a ratio of 10000",
        ),
        (lambda: tf.Sphere((0.5, 0.5), 1e9), r"Sphere.radius=1000000000.0 is past any physical value"),
        (lambda: tf.Miscible(math.inf), r"diffusivity=inf must be a finite number"),
        (lambda: tf.Scene(size=(math.inf, 1.0), fluids=[WATER]), r"Scene.size\[0\]=inf must be a finite"),
        (lambda: tf.Scene(size=(1.0, "1"), fluids=[WATER]), r"Scene.size\[1\]='1' must be a number"),
        (
            lambda: tf.Scene(size=(1.0, 1.0), fluids=[WATER], gravity=(0.0, math.inf)),
            r"Scene.gravity\[1\]=inf must be a finite number \(m/s²",
        ),
        (lambda: tf.Scene(size=(1.0, 1.0), fluids=[WATER], gravity="down"), r"gravity='down' needs 2"),
        (lambda: tf.Sphere((0.5, math.nan), 0.1), r"Sphere.center\[1\]=nan must be a finite number"),
        (lambda: tf.Sphere((0.5, 0.5), math.inf), r"Sphere.radius=inf must be a finite number"),
        (lambda: tf.Box((0.0, 0.0), (1.0, math.inf)), r"Box.hi\[1\]=inf must be a finite number"),
    ],
)
def test_scene_numbers_are_finite_numbers(build, message):
    with pytest.raises(tf.SceneError, match=message):
        build()


def test_solver_options_are_names_it_takes():
    """A misspelt option is named with the nearest one and the solver's list."""
    scene = tf.Scene(size=(0.01, 0.01), fluids=[WATER])
    with pytest.raises(tf.SceneError, match=r"unknown option 'colision' \(did you mean 'collision'\?\)"):
        tf.simulate(scene, resolution=16, colision="trt")
    with pytest.raises(tf.SceneError, match=r"method='sph'\): unknown option 'mobility'; .* spacing"):
        tf.simulate(scene, method="sph", spacing=1e-3, mobility=0.1)
    with pytest.raises(tf.SceneError, match="must be a Scene"):
        tf.simulate("drop_split.toml")


@pytest.fixture(scope="module")
def sim():
    return tf.simulate(tf.Scene(size=(0.01, 0.01), fluids=[WATER]), resolution=8, verbose=False)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda s: s.step(2.5), r"step: n=2.5 must be a whole number ≥ 0"),
        (lambda s: s.step(-5), r"step: n=-5 must be a whole number ≥ 0"),
        (lambda s: s.step("3"), r"step: n='3' must be a whole number"),
        (lambda s: s.advance(math.nan), r"advance: t=nan must be a finite number \(s\)"),
        (lambda s: s.advance(math.inf), r"advance: t=inf must be a finite number"),
        (lambda s: s.advance(-1.0), r"advance: t=-1.0 must be ≥ 0"),
        (lambda s: s.advance(1.0, max_steps=-1), r"max_steps=-1 must be a whole number ≥ 0"),
        (lambda s: next(s.chunks(1.0, 0)), r"chunks: count=0 must be a whole number ≥ 1"),
    ],
)
def test_stepping_arguments_are_checked(sim, call, message):
    steps = sim.steps_done
    with pytest.raises(tf.SceneError, match=message):
        call(sim)
    assert sim.steps_done == steps


def test_advancing_a_remainder_shorter_than_half_a_step_ends(sim):
    """``while sim.time < T: sim.advance(T - sim.time)`` ends: a positive t takes at
    least one step (the fixed step rounds to whole steps)."""
    dt, start = sim.units.dt, sim.steps_done
    end = sim.time + 10.3 * dt
    while sim.time < end:
        sim.advance(end - sim.time)
    assert sim.steps_done - start == 11
    sim.advance(0.0)
    assert sim.steps_done - start == 11


@pytest.mark.parametrize(
    "density, option, extra, message",
    [
        ("inf", "", (), r"density=inf must be a finite number"),
        ('"1000"', "", (), r"density='1000' must be a number"),
        ("1000.0", ', colision = "trt"', (), r"unknown option 'colision' \(did you mean 'collision'\?\)"),
        ("1000.0", "", ("--every", "0"), r"argument --every: '0': a whole number of steps, at least 1"),
        ("1000.0", "", ("--every", "-3"), r"argument --every: '-3': a whole number of steps"),
        ("1000.0", "", ("--checkpoint-every", "2.5"), r"--checkpoint-every: '2.5': a whole number"),
        ("1000.0", "", ("--duration", "-1"), r"argument --duration: '-1': a finite positive number \(s\)"),
        ("1000.0", "", ("--duration", "nan"), r"--duration: 'nan': a finite positive number"),
        ("1000.0", "", ("--duration", "inf"), r"--duration: 'inf': a finite positive number"),
        (
            "1000.0",
            "",
            ("--resolution", "1"),
            r"--resolution: '1': a whole number of cells along x, at least 2",
        ),
        ("1000.0", "", ("--spacing", "abc"), r"--spacing: 'abc': a finite positive number \(m\)"),
        ("1000.0", "", ("--arch", "bogus"), r"arch='bogus' is unknown; choose one of"),
    ],
)
def test_the_cli_answers_bad_input_in_one_line(tmp_path, capsys, density, option, extra, message):
    """Refused input exits 1, a bad argument 2 (argparse's usage error), in one line."""
    path = tmp_path / "scene.toml"
    path.write_text(SCENE_FILE.format(density=density, option=option))
    with pytest.raises(SystemExit) as e:
        cli.main(["run", str(path), "--out", str(tmp_path / "out"), *extra])
    usage = extra and extra[0] != "--arch"
    text = capsys.readouterr().err.rstrip("\n") if usage else str(e.value.code)
    assert e.value.code == (2 if usage else e.value.code) and "\n" not in text, text
    assert text.startswith("taichi-fluids") and re.search(message, text), text


def test_the_cli_refuses_an_unwritable_out_before_building_the_solver(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(SCENE_FILE.format(density="1000.0", option=""))
    (tmp_path / "file").write_text("")
    with pytest.raises(SystemExit) as e:
        cli.main(["run", str(path), "--out", str(tmp_path / "file" / "out")])
    assert str(e.value.code).startswith(f"taichi-fluids run: {tmp_path / 'file' / 'out'}: "), e.value.code


def test_a_damaged_checkpoint_is_refused_in_one_line(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(SCENE_FILE.format(density="1000.0", option=""))
    out = tmp_path / "out"
    out.mkdir()
    (out / "checkpoint.npz").write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(SystemExit) as e:
        cli.main(["run", str(path), "--out", str(out), "--resume"])
    assert "checkpoint.npz is damaged" in str(e.value.code) and "\n" not in str(e.value.code)


INK = tf.Fluid("ink", 1000.0, 1e-6)
DROP = tf.Circle((0.005, 0.005), 0.002)


def pair(relation, region=DROP, **scene):
    return tf.Scene(
        size=(0.01, 0.01),
        fluids=[WATER, INK],
        fill="water",
        pairs={("water", "ink"): relation},
        regions=[tf.Region("ink", region)],
        **scene,
    )


@pytest.mark.parametrize(
    "method, options, scene, message",
    [
        ("lbm", dict(dt=math.nan), {}, r"dt=nan must be a finite number \(s\)"),
        ("lbm", dict(dt=-1.0), {}, r"dt=-1.0 must be positive"),
        ("lbm", dict(velocity=math.nan), {}, r"velocity=nan must be a finite number \(m/s\)"),
        ("lbm", dict(check_every=-1), {}, r"check_every=-1 must be a whole number ≥ 0"),
        ("lbm", dict(interface_width=1e6), {}, r"interface_width=1e\+06 cells is wider than half the domain"),
        ("lbm", dict(interface_width=math.nan), {}, r"interface_width=nan must be a finite number"),
        ("lbm", dict(resolution=16.5), {}, r"resolution=16.5 must be a whole number of cells along x ≥ 2"),
        ("lbm", dict(resolution=-1), {}, r"resolution=-1 must be a whole number of cells along x ≥ 2"),
        ("sph", dict(resolution="32"), {}, r"resolution='32' must be a whole number of particles along x"),
        (
            "lbm",
            {},
            dict(region=tf.Circle((0.005, 0.005), 1e-4)),
            r"regions\[0\] \('ink'\) is 0.64 cells across at resolution=32: at least 2 cells need resolution=100",
        ),
        ("sph", dict(spacing=1.0), {}, r"spacing=1 m puts 0.01 particles across .* at most 0.0025 m"),
        ("sph", dict(spacing=math.inf), {}, r"spacing=inf must be a finite number \(m\)"),
        ("sph", dict(spacing=5e-4, support=0.5), {}, r"support=0.5 must be ≥ 1.5 \(spacings"),
        ("sph", dict(spacing=5e-4, speed=math.nan), {}, r"speed=nan must be a finite number"),
        (
            "sph",
            dict(spacing=1e-3),
            dict(region=tf.Circle((0.005, 0.005), 1e-3)),
            r"regions\[0\] \('ink'\) is 2 spacings across .* at most 0.000667 m",
        ),
    ],
)
def test_solver_options_are_checked_before_any_field(method, options, scene, message):
    kw = {"resolution": 32} if method == "lbm" and "resolution" not in options else {}
    with pytest.raises(tf.SceneError, match=message):
        tf.simulate(pair(tf.Immiscible(0.01), **scene), method=method, verbose=False, **kw, **options)


def test_scene_contents_that_cannot_run_are_refused():
    """A non-finite initial velocity, a region inside the obstacles, and a Fickian
    diffusivity past the explicit step's limit, with the largest that works."""
    with pytest.raises(tf.SceneError, match=r"Scene.velocity returned values that are not finite"):
        tf.simulate(pair(tf.Immiscible(0.01), velocity=lambda p: p * math.nan), resolution=32, verbose=False)
    with pytest.raises(tf.SceneError, match=r"regions\[0\] \('ink'\, Sphere\) lies inside the obstacles"):
        pair(tf.Immiscible(0.01), obstacles=[tf.Box((0.002, 0.002), (0.008, 0.008))])
    with pytest.raises(
        tf.SceneError,
        match=r"Miscible.diffusivity=1 m²/s is past half the explicit step's limit .* use at most",
    ):
        tf.simulate(pair(tf.Miscible(1.0)), resolution=32, verbose=False)


OIL = tf.Fluid("oil", 800.0, 1e-6)


def three(water_ink, water_oil, ink_oil, **scene):
    """Ink and oil drops in water, with the three pairs given."""
    return tf.Scene(
        size=(0.01, 0.01),
        fluids=[WATER, INK, OIL],
        fill="water",
        pairs={("water", "ink"): water_ink, ("water", "oil"): water_oil, ("ink", "oil"): ink_oil},
        regions=[tf.Region("ink", DROP), tf.Region("oil", tf.Circle((0.002, 0.002), 0.001))],
        **scene,
    )


@pytest.mark.parametrize(
    "method, build, message",
    [
        (
            "lbm",
            lambda: three(tf.Miscible(1e-9), tf.Miscible(1e-9), tf.Immiscible(0.02)),
            r"'ink' and 'oil' are immiscible but both mix with \['water'\]",
        ),
        (
            "lbm",
            lambda: three(*[tf.Immiscible(0.02)] * 3, contact_angles={"water": 60.0}),
            r"contact angles are measured against the fill 'water'",
        ),
        (
            "sph",
            lambda: three(*[tf.Immiscible(0.02)] * 3, contact_angles={"water": 60.0}),
            r"contact angles are measured against the fill 'water'",
        ),
        (
            "sph",
            lambda: three(*[tf.Immiscible(0.02)] * 3, contact_angles={"ink": 10.0, "oil": 170.0}),
            r"the contact angles give 'ink' against 'oil' cos θ = 1.97 by Young's law: no equilibrium",
        ),
        (
            "lbm",
            lambda: tf.Scene(size=(0.01, 0.01), fluids=[WATER], obstacles=[tf.Box((-1.0, -1.0), (1.0, 1.0))]),
            r"obstacles fill the whole domain",
        ),
        (
            "sph",
            lambda: tf.Scene(size=(0.01, 0.0025), fluids=[WATER], boundary={"y": "periodic"}),
            r"periodic axis y \(0.0025 m\) holds fewer than 3 kernel supports .* at most 0.000417 m",
        ),
    ],
)
def test_refusals_that_need_the_grid_come_before_any_field(method, build, message):
    """Refused once the units or the free energy are known, still before any Taichi
    field is declared."""
    scene = build()
    with declared_fields() as declared, pytest.raises(tf.SceneError, match=message):
        tf.simulate(scene, method=method, resolution=20 if method == "sph" else 16, verbose=False)
    assert not sum(declared.values()), dict(declared)
