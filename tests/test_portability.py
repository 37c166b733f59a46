"""The same kernels on two backends give the same populations to f32 round-off.

In a CPU session the other backend is Vulkan (skipped without a Vulkan device);
in any other session (``--arch vulkan``, ``--arch cuda``) it is the CPU. SPH
velocities agree to 10⁻²: the Tait pressure B((ρ/ρ0)^7 - 1) near rest turns the
backends' f32 rounding of the power (10⁻⁷) into pressure noise of order 7B·10⁻⁷,
2.5·10⁻³ of the velocity after 100 steps here.
"""

import subprocess
import sys
from pathlib import Path

import numpy as np
import portability_case
import pytest
from helpers import vulkan_available


@pytest.mark.portable
def test_backends_agree(arch, tmp_path):
    other = "vulkan" if arch == "cpu" else "cpu"
    if other == "vulkan" and not vulkan_available():
        pytest.skip("no Vulkan device on this machine (install mesa-vulkan-drivers)")
    out = tmp_path / "other.npz"
    script = Path(__file__).with_name("portability_case.py")
    r = subprocess.run([sys.executable, str(script), other, str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    theirs = np.load(out)
    for name, ours in portability_case.run().items():
        scale = np.abs(ours).max()
        assert scale > 1e-4, name  # something happened
        err = np.abs(ours - theirs[name]).max() / scale
        assert err < (1e-2 if name.startswith("sph") else 2e-5), (name, err)
