"""The demo and the command line, run as a user runs them."""
import subprocess
import sys
from pathlib import Path

import taichi as ti

ROOT = Path(__file__).resolve().parents[1]


def run(*args, timeout=300):
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=timeout)


def test_obstacle_flow_demo_2d_and_3d(tmp_path, arch):
    for dim, res in ((2, 480), (3, 192)):
        out = tmp_path / f"d{dim}"
        r = run("demos/obstacle_flow.py", "--dim", str(dim), "--resolution", str(res),
                "--steps", "40", "--snapshots", "2", "--arch", arch, "--out", str(out))
        assert r.returncode == 0, r.stderr[-3000:]
        assert "MLUPS" in r.stdout and "modelling: single-phase flow" in r.stdout
        pngs = sorted(out.glob("*.png"))
        assert [p.name for p in pngs] == ["speed_000020.png", "speed_000040.png",
                                          "vorticity_000020.png", "vorticity_000040.png"]
        img = ti.tools.imread(str(pngs[1]))
        assert img.shape[:2] == (2 * res, res // 2) and img.std() > 5


def test_info_lists_backends():
    r = run("-m", "taichi_fluids.cli", "info")
    assert r.returncode == 0, r.stderr
    assert "cpu     available, f32, f64" in r.stdout
    assert "cuda" in r.stdout and "vulkan" in r.stdout
