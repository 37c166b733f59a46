"""The demo and the command line, run as a user runs them."""

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import taichi as ti
from helpers import HUNG, run_python

import taichi_fluids as tf

ROOT = Path(__file__).resolve().parents[2]


def run(*args, timeout=HUNG):
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=ROOT, timeout=timeout)


def demo(script, dim, resolution, steps, arch, out, *options):
    """``demos/<script>.py`` with ``options`` for ``steps`` steps and two snapshots into
    ``out``; the run must succeed."""
    r = run(
        f"demos/{script}.py",
        *options,
        *("--dim", str(dim), "--resolution", str(resolution), "--steps", str(steps)),
        *("--snapshots", "2", "--arch", arch, "--out", str(out)),
    )
    assert r.returncode == 0, r.stderr[-3000:]
    return r


def test_obstacle_flow_demo_2d_and_3d(tmp_path, arch):
    for dim, res in ((2, 480), (3, 192)):
        out = tmp_path / f"d{dim}"
        r = demo("obstacle_flow", dim, res, 40, arch, out)
        assert "MLUPS" in r.stdout and "modelling: single-phase flow" in r.stdout
        pngs = sorted(out.glob("*.png"))
        assert [p.name for p in pngs] == [
            "speed_000020.png",
            "speed_000040.png",
            "vorticity_000020.png",
            "vorticity_000040.png",
        ]
        img = ti.tools.imread(str(pngs[1]))
        assert img.shape[:2] == (2 * res, res // 2) and img.std() > 5


def test_info_lists_backends():
    r = run("-m", "taichi_fluids.cli", "info")
    assert r.returncode == 0, r.stderr
    cpu = next(line.split() for line in r.stdout.splitlines() if line.split()[:1] == ["cpu"])
    assert cpu[1:] == ["available,", "f32,", "f64"], cpu
    assert "cuda" in r.stdout and "vulkan" in r.stdout


def test_drop_split_smoke_2d_and_3d(tmp_path, arch):
    for dim, res in ((2, 64), (3, 48)):
        out = tmp_path / f"s{dim}"
        r = demo("drop_split", dim, res, 6, arch, out)
        assert "density ratio 10" in r.stdout and "MLUPS" in r.stdout
        assert "exact totals equal" in r.stdout
        assert len(list(out.glob("drop_*.png"))) == 2
        assert len(list(out.glob("view_*.png"))) == (2 if dim == 3 else 0)


def drop_history(stdout):
    """The demo's drop counts over time and its amount-drift line."""
    history = stdout.split("drops over time:")[1].splitlines()[0]
    return [int(part.split(":")[1]) for part in history.split(",")], stdout.split("amount drift:")[
        1
    ].splitlines()[0]


def test_a_water_drop_in_air_falls_lands_and_splits_on_a_coarse_grid(tmp_path, arch):
    """The demo at density ratio 1000 with air's kinematic viscosity (15 times the
    drop's) for the whole 90 ms, 64 cells across in 2D and 32 in 3D: the conservative
    Allen-Cahn phase field carries it through flight and landing (the Cahn-Hilliard
    step blew up in flight at every resolution), one drop until it reaches the wedge,
    two at the end (from 67 ms; in 3D fragments at 67 ms join by 79 ms), the amounts
    exact."""
    for dim, resolution in ((2, 64), (3, 32)):
        r = run(
            "demos/drop_split.py",
            *("--ratio", "1000", "--viscosity-ratio", "15", "--dim", str(dim)),
            *("--resolution", str(resolution), "--arch", arch, "--out", str(tmp_path / f"d{dim}")),
        )
        assert r.returncode == 0, r.stderr[-3000:]
        assert "Allen-Cahn" in r.stdout
        counts, drift = drop_history(r.stdout)
        assert counts[:5] == [1] * 5 and counts[-2:] == [2, 2], (dim, counts)
        assert "exact totals equal" in drift, drift


def test_drop_split_with_particles_smoke_2d_and_3d(tmp_path, arch):
    for dim, res in ((2, 32), (3, 16)):
        out = tmp_path / f"p{dim}"
        r = demo("drop_split", dim, res, 20, arch, out, "--method", "sph")
        assert "SP08 density contrast" in r.stdout and "M particle-steps/s" in r.stdout
        assert "drops 1" in r.stdout and "exact totals equal" in r.stdout
        assert "(acoustic limit)" in r.stdout
        assert re.search(r"; not in SPH: nothing$", r.stdout, re.M), r.stdout
        pngs = sorted(out.glob("drop_*.png"))
        assert len(pngs) == 2 and ti.tools.imread(str(pngs[-1])).std() > 5
        assert len(list(out.glob("view_*.png"))) == (2 if dim == 3 else 0)


def mixing_demo_runs(script, tmp_path, arch, resolutions):
    """Ten steps of ``demos/<script>.py`` for each (method, dim): each run must succeed,
    model all its scene asks for ('not in SPH: nothing'), say its amounts are exact
    and write two snapshots; yields (method, stdout, the last snapshot)."""
    for method, dim, res in resolutions:
        out = tmp_path / f"{method}{dim}"
        r = demo(script, dim, res, 10, arch, out, "--method", method)
        assert re.search(rf"; not in {method.upper()}: nothing$", r.stdout, re.M), r.stdout
        assert "exact totals equal" in r.stdout
        pngs = sorted(out.glob(f"{script}_*.png"))
        assert len(pngs) == 2
        assert len(list(out.glob("view_*.png"))) == (2 if dim == 3 else 0)
        yield method, r.stdout, pngs[-1]


def test_separation_smoke_both_methods_2d_and_3d(tmp_path, arch):
    """``demos/separation.py``: a few steps of each method in 2D and 3D print each
    fluid's mean height, the shares in their layers and exact amounts, and write
    the snapshots."""
    for _method, stdout, png in mixing_demo_runs(
        "separation", tmp_path, arch, (("lbm", 2, 32), ("lbm", 3, 24), ("sph", 2, 24), ("sph", 3, 24))
    ):
        assert "mean height oil" in stdout and "in their layers: oil" in stdout, stdout
        assert ti.tools.imread(str(png)).std() > 5


def test_puddle_smoke_both_methods_2d_and_3d(tmp_path, arch):
    """``demos/puddle.py``: a few steps of each method in 2D and 3D print the base
    and contact angle lines (or that the drop is not on the floor yet) and exact
    amounts, and write the snapshots; both model the wetting."""
    for method, stdout, _ in mixing_demo_runs(
        "puddle", tmp_path, arch, (("lbm", 2, 64), ("lbm", 3, 64), ("sph", 2, 40), ("sph", 3, 20))
    ):
        assert re.search(
            r"base +\d\.\d\d mm  (contact angle +\d+\.\d°|not on the floor yet) \(scene 50°\)", stdout
        )
        landed = re.search(r"contact angle \d+\.\d° against the scene's 50°", stdout)
        assert landed or "the drop has not reached the floor yet: run more --steps" in stdout, stdout
        assert "wetting" in stdout.split("skipped:")[0], (method, stdout)


def test_ink_smoke_both_methods_2d_and_3d(tmp_path, arch):
    """``demos/ink.py``: a few steps of each method in 2D and 3D print the ink's
    spread, the diffusivity line, one oil drop and exact amounts, and write the
    snapshots; both model the Fickian mixing."""
    for _method, stdout, _ in mixing_demo_runs(
        "ink", tmp_path, arch, (("lbm", 2, 64), ("lbm", 3, 64), ("sph", 2, 40), ("sph", 3, 20))
    ):
        assert "ink σ_y" in stdout and "oil drops at the end 1" in stdout, stdout
        assert "Fickian mixing" in stdout.split("skipped:")[0], stdout


@pytest.mark.slow
def test_ink_diffuses_at_the_scene_diffusivity(tmp_path, arch):
    """The ink demo on the lattice at 64 cells across: the diffusivity read from the
    growth of the ink's variance is the scene's 10⁻⁶ m²/s within 10 %, and the oil
    stays one drop."""
    r = run("demos/ink.py", "--resolution", "64", "--arch", arch, "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr[-3000:]
    line = r.stdout.split("ink diffusivity from dσ_y²/dt: ")[1].splitlines()[0]
    assert abs(float(line.split()[0]) / 1e-6 - 1) < 0.10, line
    assert line.endswith("oil drops at the end 1"), line


@pytest.mark.slow
def test_drop_split_default_run_splits_the_drop(tmp_path, arch):
    """The headline demo as README runs it: one drop, then two, no amount lost."""
    r = run("demos/drop_split.py", "--arch", arch, "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr[-3000:]
    counts, drift = drop_history(r.stdout)
    assert counts[0] == 1 and counts[-1] == 2, counts
    assert all(float(v) < 1e-5 for v in drift.split("(")[0].replace(",", " ").split()[1::2]), drift


def test_throughput_benchmark_harness(tmp_path):
    """The benchmark's quick mode runs and reports each row against the roofline."""
    import json

    out = tmp_path / "t.json"
    r = run("benchmarks/throughput.py", "--quick", "--reps", "1", "--json", str(out))
    assert r.returncode == 0, r.stderr[-3000:]
    result = json.loads(out.read_text())
    assert all(row["bandwidth_gb_s"] > 0 and row["working_set_mb"] > 0 for row in result["rows"])
    assert all(sum(row["bytes_per_field"].values()) == row["bytes_per_cell"] for row in result["rows"])
    assert all(v > 0 for v in result["host_overhead_us_per_step"].values())
    assert [row["fluids"] for row in result["rows"]] == [1, 1, 2, 3, 3]
    assert [row["mixing"] for row in result["rows"]] == [False] * 4 + [True]
    assert [row["bytes_per_cell"] for row in result["rows"]] == [72, 152, 152, 232, 276]
    assert all(row["mlups"] > 0 and 0 < row["percent_of_roofline"] for row in result["rows"])
    flows = [(row["flow"], row["reorder"], row["particles"]) for row in result["sph"]]
    assert flows == [
        ("tank", True, 400),
        ("column", True, 400),
        ("shuffled", True, 400),
        ("shuffled", False, 400),
    ]
    assert all(row["particle_steps_per_s"] > 0 and 0 <= row["rebuilt"] <= 1 for row in result["sph"])


def test_run_a_scene_file_on_the_lattice_and_with_particles(tmp_path, arch):
    """``taichi-fluids run drop_split`` (the package scene): each method runs to the duration
    asked for, writes a snapshot and an export every ``--every`` steps (the export read
    back: the lattice's cells, or every particle), and reports the amounts unchanged."""
    import meshio

    lbm = run(
        "-m",
        "taichi_fluids.cli",
        "run",
        "drop_split",
        "--resolution",
        "32",
        "--duration",
        "0.002",
        "--every",
        "40",
        "--animate",
        "--arch",
        arch,
        "--out",
        str(tmp_path / "lbm"),
    )
    assert lbm.returncode == 0, lbm.stderr[-3000:]
    assert "lbm on " in lbm.stdout and "amounts unchanged" in lbm.stdout
    steps = int(lbm.stdout.split(" steps to t = ")[0].split()[-1])
    vtus = sorted((tmp_path / "lbm").glob("fields_*.vtu"))
    assert len(vtus) == -(-steps // 40) == len(list((tmp_path / "lbm").glob("fluids_*.png")))
    assert f"animation of {len(vtus)} frames: {tmp_path / 'lbm' / 'animation.gif'}" in lbm.stdout
    cells = meshio.read(vtus[-1]).cell_data
    assert len(cells["c_drop"][0]) == 32 * 48 and 0 < cells["c_drop"][0].sum() < 32 * 48
    sph = run(
        "-m",
        "taichi_fluids.cli",
        "run",
        "drop_split",
        "--method",
        "sph",
        "--spacing",
        "0.001",
        "--duration",
        "0.001",
        "--every",
        "200",
        "--arch",
        arch,
        "--out",
        str(tmp_path / "sph"),
    )
    assert sph.returncode == 0, sph.stderr[-3000:]
    assert "sph on " in sph.stdout and "amounts unchanged" in sph.stdout
    points = meshio.read(sorted((tmp_path / "sph").glob("fields_*.vtu"))[-1]).point_data
    assert len(points["fluid"]) > 300 and set(points["fluid"]) == {0, 1}


def test_run_names_what_a_scene_file_lacks(tmp_path):
    missing = run("-m", "taichi_fluids.cli", "run", "obstacle_flow", "--method", "sph")
    assert missing.returncode == 1
    assert (
        "run.sph: no resolution; add sph = { resolution = ... } to [run] or pass --resolution"
        in missing.stderr
    )
    bad = tmp_path / "bad.toml"
    bad.write_text('size = [1.0, 1.0]\n[[fluids]]\nname = "water"\nviscosity = -1.0\n')
    r = run("-m", "taichi_fluids.cli", "run", str(bad))
    assert (
        r.returncode == 1 and f"{bad}: fluids[0]: Fluid 'water': viscosity=-1.0 must be positive" in r.stderr
    )


def _final_state(out):
    from taichi_fluids import checkpoint

    state, _ = checkpoint.load(out / "checkpoint.npz")
    return state


def test_run_a_3d_scene_file_draws_views_from_the_camera_asked_for(tmp_path, arch):
    """A 3D scene file: a 3D view beside each mid-plane snapshot, joined into the
    animation; --camera moves the view; bad or 2D-only camera options are refused."""
    scene = tmp_path / "drop3d.toml"
    scene.write_text(
        tf.scenefile.text("drop_split")
        .replace("size = [0.016, 0.024]", "size = [0.016, 0.024, 0.008]")
        .replace("gravity = [0.0, -9.81]", "gravity = [0.0, -9.81, 0.0]")
        .replace("center = [0.008, 0.02]", "center = [0.008, 0.02, 0.004]")
    )
    views = {}
    for name, camera in (("framed", ()), ("above", ("--camera", "0.008,0.1,0.004"))):
        r = run(
            "-m",
            "taichi_fluids.cli",
            "run",
            str(scene),
            "--resolution",
            "32",
            "--duration",
            "0.0004",
            "--every",
            "5",
            "--animate",
            "--arch",
            arch,
            "--out",
            str(tmp_path / name),
            *camera,
        )
        assert r.returncode == 0, r.stderr[-3000:]
        frames = sorted((tmp_path / name).glob("view_*.png"))
        assert len(frames) == len(list((tmp_path / name).glob("fluids_*.png"))) >= 2
        assert f"animation of {len(frames)} frames" in r.stdout
        views[name] = ti.tools.imread(str(frames[0]))[..., :3].astype(float)
    assert views["framed"].shape == views["above"].shape == (800, 600, 3)
    assert np.abs(views["framed"] - views["above"]).mean() > 5
    bad = run("-m", "taichi_fluids.cli", "run", str(scene), "--camera", "1,2")
    assert bad.returncode == 2 and "give three numbers in metres" in bad.stderr
    flat = run("-m", "taichi_fluids.cli", "run", "drop_split", "--lookat", "0,0,0")
    assert flat.returncode == 1 and "is a 2D scene" in flat.stderr


def _cli_run(*args):
    return ["-m", "taichi_fluids.cli", "run", "drop_split", *args]


def test_resumed_run_is_bit_identical(tmp_path, arch):
    """Particles: a run to 1 ms, and a run to 0.5 ms resumed to 1 ms from its
    checkpoint, end in the same state bit for bit (positions, velocities, time)."""
    common = ("--method", "sph", "--spacing", "0.001", "--every", "100", "--arch", arch)
    whole = run(*_cli_run(*common, "--duration", "0.001", "--out", str(tmp_path / "whole")))
    assert whole.returncode == 0, whole.stderr[-3000:]
    half = run(*_cli_run(*common, "--duration", "0.0005", "--out", str(tmp_path / "split")))
    assert half.returncode == 0, half.stderr[-3000:]
    midway = _final_state(tmp_path / "split")["steps_done"]
    rest = run(*_cli_run(*common, "--duration", "0.001", "--resume", "--out", str(tmp_path / "split")))
    assert rest.returncode == 0, rest.stderr[-3000:]
    assert f"resumed from {tmp_path / 'split' / 'checkpoint.npz'} at step {midway}" in rest.stdout
    a, b = _final_state(tmp_path / "whole"), _final_state(tmp_path / "split")
    assert 0 < midway < a["steps_done"] == b["steps_done"] and a["time"] == b["time"]
    assert np.array_equal(a["x"], b["x"]) and np.array_equal(a["v"], b["v"])


def test_stopped_run_checkpoints_and_resumes(tmp_path, arch):
    """The lattice: SIGTERM during a long run writes a checkpoint and exits 143;
    resumed to 40 steps past the stop, the run ends bit for bit where an
    uninterrupted run to that time does; a checkpoint of other settings is refused."""
    import signal
    import time

    common = ("--resolution", "32", "--every", "20", "--arch", arch)
    out = tmp_path / "stopped"
    proc = subprocess.Popen(
        [sys.executable, *_cli_run(*common, "--duration", "100", "--out", str(out))],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    while proc.poll() is None and not list(out.glob("fluids_*.png")):
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    stdout, _ = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM and "continue with --resume" in stdout, stdout
    stopped = _final_state(out)["steps_done"]
    scene, _ = tf.scenefile.load("drop_split")
    end = str((stopped + 40) * tf.simulate(scene, resolution=32, verbose=False).units.dt)
    rest = run(*_cli_run(*common, "--duration", end, "--resume", "--out", str(out)))
    assert rest.returncode == 0, rest.stderr[-3000:]
    whole = run(*_cli_run(*common, "--duration", end, "--out", str(tmp_path / "whole")))
    assert whole.returncode == 0, whole.stderr[-3000:]
    a, b = _final_state(tmp_path / "whole"), _final_state(out)
    assert a["steps_done"] == b["steps_done"] == stopped + 40
    fields = [k for k in a if isinstance(a[k], np.ndarray) and a[k].ndim > 0]
    assert fields == ["f", "g0"] and all(np.array_equal(a[k], b[k]) for k in fields)
    other = run(*_cli_run("--resolution", "40", "--duration", end, "--resume", "--out", str(out)))
    assert other.returncode == 1 and "was written for another scene, method or options" in other.stderr


def test_readme_python_block_runs(tmp_path):
    """README's ``python`` block as written, at 32 cells and 1 ms instead of 128 cells
    and 10 ms: it runs, writes its snapshot and export, and restores its state."""
    readme = (ROOT / "README.md").read_text()
    (block,) = re.findall(r"```python\n(.*?)```", readme, re.S)
    assert "resolution=128" in block and "sim.advance(0.01)" in block
    code = block.replace("resolution=128", "resolution=32").replace("sim.advance(0.01)", "sim.advance(0.001)")
    code += "\nsim.restore(saved)\nprint('STEPS', sim.steps_done, sorted(sim.fields()), sim.amounts()['drop'].exact > 0)\n"
    r = run_python(code, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    assert re.search(r"STEPS [1-9]\d* \[.*'concentration'.*\] True", r.stdout), r.stdout[-2000:]
    assert (tmp_path / "fluids_end.png").stat().st_size > 0 and (tmp_path / "end.vtu").stat().st_size > 0
