"""3D views: the camera frames the scene, both renderers draw the c = ½ surface of
a sphere where the camera's projection puts it and as large, lit; obstacles grey,
the fill left out, particles coloured by fluid; without Vulkan one line says
which renderer was used."""

import numpy as np
import pytest
from helpers import run_python
from scipy.spatial import ConvexHull

import taichi_fluids as tf
from taichi_fluids import render, render3d
from taichi_fluids.render3d import Camera

MM = 1e-3
CENTRE, RADIUS = np.array([1.5, 2.5, 2.0]) * MM, 0.8 * MM
OBSTACLE = tf.Box((2.5 * MM, 0.0, 1.0 * MM), (3.5 * MM, 1.5 * MM, 3.0 * MM))
SCENE = tf.Scene(
    size=(4 * MM,) * 3,
    fill="a",
    fluids=[tf.Fluid("a", 1000.0, 1e-5), tf.Fluid("b", 1000.0, 1e-5)],
    pairs={("a", "b"): tf.Immiscible(0.02)},
    regions=[tf.Region("b", tf.Sphere(tuple(CENTRE), RADIUS))],
    obstacles=[OBSTACLE],
    gravity=(0.0, -9.81, 0.0),
)
OVERHEAD = Camera(position=(2 * MM, 14 * MM, 9 * MM), lookat=(2 * MM, 1 * MM, 2 * MM), fov=30)


def picture(sim, tmp_path, backend, camera=None, name="v.png", **options):
    used = render3d.view(sim, tmp_path / name, camera=camera, backend=backend, **options)
    assert used == backend
    import imageio.v3 as iio

    img = iio.imread(str(tmp_path / name))[..., :3].astype(float)
    assert img.shape == (render3d.SIZE[1], render3d.SIZE[0], 3)
    return img[::-1].transpose(1, 0, 2)  # indexed [x, y], y up, like Camera.project


def silhouette_area(camera):
    """Pixels covered by the sphere's projection: the convex hull of its surface's."""
    k = np.arange(20000) + 0.5
    polar, azimuth = np.arccos(1 - 2 * k / len(k)), np.pi * (1 + 5**0.5) * k
    surface = CENTRE + RADIUS * np.stack(
        [np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth), np.cos(polar)], -1
    )
    return ConvexHull(camera.project(surface)).volume


def pixel(img, camera, point):
    i, j = np.round(camera.project(point)).astype(int)
    return img[i, j]


def check_view(img, camera, area_tolerance):
    """The drop (b, blue) covers its projected silhouette's area, centred where the
    camera projects the sphere's centre, and is shaded; the obstacle's centre is grey;
    a point of the fill is not drawn."""
    drop = img[..., 2] - img[..., 0] > 25
    area = silhouette_area(camera)
    assert drop.sum() == pytest.approx(area, rel=area_tolerance)
    centroid = np.argwhere(drop).mean(0)
    assert np.linalg.norm(centroid - camera.project(CENTRE)) < 0.05 * np.sqrt(area)
    blue = img[..., 2][drop]
    assert blue.max() - blue.min() > 60  # lit, not flat
    grey = pixel(img, camera, (3.0 * MM, 1.5 * MM, 2.0 * MM))  # the obstacle's top face
    assert np.ptp(grey) < 8 and 40 < grey.mean() < 200
    empty = pixel(img, camera, (1.0 * MM, 0.8 * MM, 3.0 * MM))  # fill only, below the drop
    assert empty.min() > 220


def test_camera_frames_the_scene_from_above_and_in_front():
    cam = Camera.framing(SCENE)
    corners = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)]) * SCENE.size
    p = cam.project(corners)
    assert (p > 0).all() and (p < render3d.SIZE).all()
    assert np.allclose(cam.project(np.array(SCENE.size) / 2), np.array(render3d.SIZE) / 2)
    assert cam.position[1] > SCENE.size[1] and cam.position[2] > SCENE.size[2]  # above, in front
    lying = tf.Scene(size=(4 * MM, 2 * MM, 1 * MM), fluids=[tf.Fluid("a")], gravity=(0, 0, -9.81))
    cam = Camera.framing(lying, zoom=2)
    assert cam.up == (0.0, 0.0, 1.0)
    centre = np.array(lying.size) / 2
    assert cam.project(centre + [0, 0, MM])[1] > cam.project(centre)[1]  # up is up
    far = Camera.framing(lying)
    assert np.linalg.norm(np.subtract(far.position, centre)) == pytest.approx(
        2 * np.linalg.norm(np.subtract(cam.position, centre))
    )
    with pytest.raises(ValueError, match="equals lookat"):
        Camera((1, 1, 1), (1, 1, 1)).basis()
    down = Camera((0, 1, 0), (0, 0, 0)).basis()  # looking along up
    assert np.allclose(np.abs(np.array(down) @ np.array(down).T), np.eye(3), atol=1e-12)


@pytest.fixture(scope="module")
def lattice():
    return tf.simulate(SCENE, resolution=32, verbose=False)


@pytest.mark.portable
def test_builtin_view_of_the_lattice(lattice, tmp_path):
    """The ray-marched c = ½ sphere covers its silhouette within 5 %, from the framed
    camera and from one overhead."""
    for camera in (Camera.framing(SCENE), OVERHEAD):
        check_view(picture(lattice, tmp_path, "builtin", camera), camera, 0.05)


def test_ggui_view_of_the_lattice_matches_the_builtin(lattice, tmp_path):
    reason = render.ggui_unavailable()
    if reason:
        pytest.skip(f"GGUI needs a Vulkan device (install mesa-vulkan-drivers): {reason}")
    for camera in (Camera.framing(SCENE), OVERHEAD):
        ggui = picture(lattice, tmp_path, "ggui", camera, "g.png")
        check_view(ggui, camera, 0.05)
        builtin = picture(lattice, tmp_path, "builtin", camera, "b.png")
        a, b = (img[..., 2] - img[..., 0] > 25 for img in (ggui, builtin))
        assert (a & b).sum() / (a | b).sum() > 0.95  # the same drop, pixel for pixel


def test_views_of_particles(tmp_path):
    """SPH, 4 spacings to the drop's radius: GGUI draws the drop's particles (blue
    spheres of radius ½ spacing, silhouette +13 %), not the fill's; the built-in renderer
    draws the ½ level of the drop's share of the particles (smoothed over 3 cells, -15 %)."""
    sim = tf.simulate(SCENE, method="sph", spacing=0.2 * MM, verbose=False)
    camera = Camera.framing(SCENE)
    check_view(picture(sim, tmp_path, "builtin", camera), camera, 0.2)
    if render.ggui_unavailable() is None:
        img = picture(sim, tmp_path, "ggui", camera, "g.png")
        check_view(img, camera, 0.2)
        drawn = render3d.view(sim, tmp_path / "a.png", fluids=["a", "b"], camera=camera)
        assert drawn == "ggui"
        import imageio.v3 as iio

        with_fill = iio.imread(str(tmp_path / "a.png"))[::-1].transpose(1, 0, 2)[..., :3].astype(float)
        corners = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)]) * SCENE.size
        covered = (with_fill.min(-1) < 250).sum() / ConvexHull(camera.project(corners)).volume
        hidden = (with_fill[..., 2] - with_fill[..., 0] > 25).sum() / silhouette_area(camera)
        assert covered > 0.9 and hidden < 0.01  # the fill's particles fill the box, hide the drop
    with pytest.raises(ValueError, match="unknown fluids \\['oil'\\]"):
        render3d.view(sim, tmp_path / "x.png", fluids=["oil"])


def test_refuses_what_it_cannot_draw(tmp_path):
    flat = tf.Scene(size=(1 * MM, 1 * MM), fluids=[tf.Fluid("a")])
    sim = tf.simulate(flat, resolution=8, verbose=False)
    with pytest.raises(ValueError, match="draws 3D scenes"):
        render3d.view(sim, tmp_path / "x.png")
    with pytest.raises(ValueError, match="3D views need a 3D scene"):
        Camera.framing(flat)
    single = tf.simulate(tf.Scene(size=(1 * MM,) * 3, fluids=[tf.Fluid("a")]), resolution=8, verbose=False)
    with pytest.raises(ValueError, match="single-fluid lattice has no interfaces"):
        render3d.view(single, tmp_path / "x.png")


def test_without_vulkan_one_line_says_what_is_used(tmp_path):
    code = (
        "import numpy as np, taichi_fluids as tf\n"
        "import test_render3d as t\n"
        "tf.init('cpu')\n"
        "sim = tf.simulate(t.SCENE, resolution=16, verbose=False)\n"
        f"print(tf.render3d.view(sim, r'{tmp_path}/a.png'))\n"
        f"print(tf.render.snapshot(np.random.rand(30, 20), r'{tmp_path}/b.png'))\n"
        f"print(tf.render3d.view(sim, r'{tmp_path}/c.png'))\n"
    )
    import os

    here = os.path.dirname(__file__)  # this module, and the tests' helpers one folder up
    path = os.pathsep.join([here, os.path.dirname(here), os.environ.get("PYTHONPATH", "")])
    r = run_python(
        code,
        env={
            "VK_ICD_FILENAMES": "/nonexistent.json",
            "VK_DRIVER_FILES": "/nonexistent.json",
            "PYTHONPATH": path,
        },
    )
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert lines[-3:] == ["builtin"] * 3
    notices = [line for line in lines if "GGUI snapshots unavailable" in line]
    assert len(notices) == 1 and "ray-marched isosurfaces for 3D views" in notices[0]
    assert (tmp_path / "c.png").stat().st_size > 1000
