"""Snapshots: both writers give a non-blank PNG of the expected size."""

import numpy as np
import pytest
import taichi as ti
from helpers import WATER, run_python

import taichi_fluids as tf
from taichi_fluids import render


def read(path):
    img = ti.tools.imread(str(path))  # indexed [x, y, channel], y up
    return img[..., :3].astype(float)


def field():
    x, y = np.meshgrid(np.linspace(0, 1, 120), np.linspace(0, 1, 40), indexing="ij")
    return np.sin(6 * x) * y, x > 0.9


def check_image(path, shape):
    img = read(path)
    assert img.shape[:2] == shape
    assert img.std() > 20  # not blank
    # low values (y = 0, bottom row) map to viridis' dark purple, obstacles to grey
    assert np.allclose(img[10, 0], [68, 1, 84], atol=3)
    assert np.allclose(img[-1, 20], [89, 89, 89], atol=3)


def test_builtin_writer(tmp_path):
    values, mask = field()
    used = render.snapshot(values, tmp_path / "a.png", vmin=0, vmax=1, mask=mask, scale=3, backend="builtin")
    assert used == "builtin"
    check_image(tmp_path / "a.png", (360, 120))


def test_ggui_writer(tmp_path):
    reason = render.ggui_unavailable()
    if reason:
        pytest.skip(f"GGUI needs a Vulkan device (install mesa-vulkan-drivers): {reason}")
    values, mask = field()
    assert (
        render.snapshot(values, tmp_path / "b.png", vmin=0, vmax=1, mask=mask, scale=3, backend="ggui")
        == "ggui"
    )
    check_image(tmp_path / "b.png", (360, 120))


def test_ggui_leaves_no_imgui_ini_behind(tmp_path):
    """GGUI windows of two sizes (one remade, one alive at exit) write their PNGs into
    the working directory and nothing else: ImGui's imgui.ini goes elsewhere."""
    if render.ggui_unavailable():
        pytest.skip(f"GGUI needs a Vulkan device (install mesa-vulkan-drivers): {render.ggui_unavailable()}")
    code = (
        "import numpy as np, taichi_fluids as tf\n"
        "from taichi_fluids import render\n"
        "tf.init('cpu')\n"
        "print(render.write_png(np.random.rand(30, 20, 3), 'a.png'))\n"
        "print(render.write_png(np.random.rand(40, 20, 3), 'b.png'))\n"
    )
    r = run_python(code, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.split()[-2:] == ["ggui", "ggui"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png", "b.png"]


def test_without_vulkan_falls_back_and_says_why_once(tmp_path):
    code = (
        "import numpy as np, taichi_fluids as tf\n"
        "from taichi_fluids import render\n"
        "tf.init('cpu')\n"
        f"print(render.snapshot(np.random.rand(30, 20), r'{tmp_path}/c.png'))\n"
        f"print(render.snapshot(np.random.rand(30, 20), r'{tmp_path}/d.png'))\n"
    )
    r = run_python(
        code, env={"VK_ICD_FILENAMES": "/nonexistent.json", "VK_DRIVER_FILES": "/nonexistent.json"}
    )
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert lines[-2:] == ["builtin", "builtin"]
    notices = [line for line in lines if "GGUI snapshots unavailable" in line]
    assert len(notices) == 1 and "using the built-in PNG writer" in notices[0]
    assert read(tmp_path / "d.png").shape[:2] == (390, 260)


def test_solver_snapshot_3d_mid_plane(tmp_path):
    scene = tf.Scene(
        size=(1e-3, 0.5e-3, 0.5e-3),
        fluids=[WATER],
        boundary={"x": "periodic"},
        obstacles=[tf.Sphere((0.5e-3, 0.25e-3, 0.25e-3), 0.1e-3)],
        velocity=lambda p: 0 * p + [1e-3, 0, 0],
    )
    sim = tf.simulate(scene, resolution=24, verbose=False)
    sim.step(5)
    path = render.overview(sim, tmp_path, "e", scale=4, backend="builtin")
    assert path == tmp_path / "speed_e.png"
    img = read(path)
    assert img.shape[:2] == (96, 48)
    assert np.allclose(img[48, 24], np.array(render.SOLID_COLOR) * 255, atol=2)  # the sphere's slice


def test_snapshots_join_into_a_gif(tmp_path):
    """Three snapshots become a three-frame GIF of their size, each frame the PNG
    within GIF's 256-colour palette (mean difference under 3 of 255)."""
    iio = pytest.importorskip("imageio.v3", reason="animations need imageio (pip install -e '.[export]')")
    values, mask = field()
    frames = []
    for k in range(3):
        frames.append(tmp_path / f"f{k}.png")
        render.snapshot(np.roll(values, 20 * k, axis=0), frames[-1], mask=mask, backend="builtin")
    path = render.animate(frames, tmp_path / "run.gif", fps=5)
    movie = iio.imread(str(path), index=None)
    png = [iio.imread(str(f))[..., :3].astype(float) for f in frames]
    assert movie.shape[0] == 3 and movie.shape[1:3] == png[0].shape[:2]
    for frame, expected in zip(movie, png):
        assert np.abs(frame[..., :3].astype(float) - expected).mean() < 3
    assert np.abs(png[0] - png[2]).mean() > 3  # the frames do differ


def test_animation_without_imageio_keeps_the_frames(tmp_path, monkeypatch, capsys):
    import sys

    monkeypatch.setitem(sys.modules, "imageio", None)
    monkeypatch.setitem(sys.modules, "imageio.v3", None)
    assert render.animate([tmp_path / "a.png"], tmp_path / "run.gif") is None
    assert "imageio is not installed; the frames stay as PNG files" in capsys.readouterr().out
    assert not (tmp_path / "run.gif").exists()
