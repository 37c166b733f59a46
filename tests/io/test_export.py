"""meshio export: every file read back with meshio, its arrays against the solver's."""

import sys

import meshio
import numpy as np
import pytest

import taichi_fluids as tf
from taichi_fluids import export
from taichi_fluids.studies.validation import DX, drop


def _lattice(dim):
    sim = tf.simulate(
        drop(16 if dim == 2 else 8, 4 if dim == 2 else 2.5, dim=dim, ratio=10.0),
        resolution=16 if dim == 2 else 8,
        verbose=False,
    )
    sim.step(20)
    return sim


@pytest.mark.parametrize("dim", [2, 3])
def test_lattice_cells_round_trip(tmp_path, dim):
    """VTU of the phase-field lattice: cell k's corners average to its centre
    (k + ½)Δx, and density, pressure, velocity, solid and each concentration read
    back equal to ``fields()`` in [x, y(, z)] order."""
    sim = _lattice(dim)
    path = export.write(tmp_path / "lattice.vtu", export.lattice_mesh(sim))
    mesh = meshio.read(path)
    f = sim.fields()
    shape = f["density"].shape
    centres = mesh.points[mesh.cells[0].data].mean(1)[:, :dim]
    index = np.stack(np.meshgrid(*[np.arange(n) for n in shape], indexing="ij"), -1).reshape(-1, dim)
    assert np.allclose(centres, (index + 0.5) * DX, rtol=0, atol=1e-12)
    data = {k: v[0] for k, v in mesh.cell_data.items()}
    assert np.array_equal(data["density"], f["density"].ravel())
    assert np.array_equal(data["pressure"], f["pressure"].ravel())
    assert np.array_equal(data["velocity"][:, :dim], f["velocity"].reshape(-1, dim))
    assert data["velocity"].shape[1] == 3 and not data["velocity"][:, dim:].any()
    assert np.array_equal(data["solid"], f["solid"].ravel().astype(np.int32))
    for name in ("drop", "host"):
        assert np.array_equal(data[f"c_{name}"], f["concentration"][name].ravel())
    assert 0 < data["c_drop"].sum() < len(data["c_drop"])


def test_particles_round_trip(tmp_path):
    """VTU point cloud of SPH particles: positions (z = 0 in 2D), fluid, density,
    pressure and velocity read back equal."""
    scene = tf.Scene(
        size=(0.02, 0.02),
        fluids=[tf.Fluid("drop", 1000.0, 1e-5), tf.Fluid("light", 100.0, 1e-5)],
        fill="light",
        pairs={("drop", "light"): tf.Immiscible(0.072)},
        regions=[tf.Region("drop", tf.Circle((0.01, 0.01), 0.004))],
        gravity=(0.0, -9.81),
    )
    sim = tf.simulate(scene, method="sph", spacing=0.001, verbose=False)
    sim.step(30)
    path = export.write(tmp_path / "particles.vtu", export.particle_mesh(sim))
    mesh = meshio.read(path)
    f = sim.fields()
    assert np.array_equal(mesh.points[:, :2], f["position"].astype(np.float64))
    assert not mesh.points[:, 2].any()
    assert np.array_equal(mesh.point_data["fluid"], f["fluid"])
    for key in ("density", "pressure"):
        assert np.array_equal(mesh.point_data[key], f[key]), key
    assert np.array_equal(
        mesh.point_data["velocity"], np.hstack([f["velocity"], np.zeros((len(f["velocity"]), 1))])
    )
    assert (mesh.point_data["fluid"] == 0).sum() == sim.amounts()["drop"].exact


def test_xdmf_series_round_trip(tmp_path):
    """An XDMF time series of three states: one mesh, each step's time and data read
    back equal to the fields at that step."""
    pytest.importorskip("h5py", reason="XDMF's HDF5 data need h5py (pip install -e '.[export]')")
    sim = _lattice(2)
    path, written = tmp_path / "run.xdmf", []
    with export.Series(path) as series:
        for _ in range(3):
            sim.step(5)
            mesh = export.lattice_mesh(sim)
            series.write(sim.steps_done, mesh)
            written.append((sim.steps_done, mesh.cell_data["c_drop"][0]))
    with meshio.xdmf.TimeSeriesReader(str(path)) as reader:
        points, cells = reader.read_points_cells()
        assert len(cells[0].data) == 16 * 16 and len(points) == 17 * 17
        for k, (step, c) in enumerate(written):
            t, _, cell_data = reader.read_data(k)
            assert t == step and np.array_equal(cell_data["c_drop"][0], c)


@pytest.mark.parametrize("dim, suffix", [(3, ".ply"), (3, ".obj"), (2, ".vtu")])
def test_interface_of_a_sphere(tmp_path, dim, suffix):
    """The c = ½ surface of a tanh profile around a sphere (circle) of radius 10 cells
    lies on it within 0.5 % of the radius (0.11 % in 2D and 3D); written and read back with the same
    vertices and cells (triangles in 3D, closed line segments in 2D)."""
    pytest.importorskip("skimage", reason="interfaces need scikit-image (pip install -e '.[export]')")
    n, spacing, radius = 32, 0.5e-3, 5e-3
    centre = np.array([n / 2 * spacing] * dim)
    x = (np.stack(np.meshgrid(*[np.arange(n)] * dim, indexing="ij"), -1) + 0.5) * spacing
    c = 0.5 * (1 - np.tanh((np.linalg.norm(x - centre, axis=-1) - radius) / (2 * spacing)))
    mesh = export.interface_mesh(c, spacing)
    r = np.linalg.norm(mesh.points[:, :dim] - centre, axis=1)
    assert len(r) > 50 and np.abs(r / radius - 1).max() < 0.005
    back = meshio.read(export.write(tmp_path / f"interface{suffix}", mesh))
    assert np.allclose(back.points[:, :dim], mesh.points[:, :dim], atol=1e-9)
    kind = "triangle" if dim == 3 else "line"
    assert back.cells[0].type == kind
    assert np.array_equal(back.cells[0].data, mesh.cells[0].data)


def test_a_missing_extra_is_named(monkeypatch, tmp_path):
    """Without scikit-image or h5py, the error names the package and the extra."""
    monkeypatch.setitem(sys.modules, "skimage.measure", None)
    monkeypatch.setitem(sys.modules, "h5py", None)
    with pytest.raises(
        ModuleNotFoundError, match=r"interface_mesh needs scikit-image: pip install scikit-image"
    ):
        export.interface_mesh(np.zeros((4, 4)), 1.0)
    with pytest.raises(ModuleNotFoundError, match=r"an XDMF series needs h5py: .*taichi_fluids\[export\]"):
        export.Series(tmp_path / "s.xdmf")
