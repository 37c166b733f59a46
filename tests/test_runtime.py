"""runtime.init: the one ti.init, the arch really used, refusals."""

import pytest
from helpers import run_python, vulkan_available

import taichi_fluids as tf
from taichi_fluids import runtime


def test_reports_the_arch_in_use(arch):
    assert runtime.arch() == arch
    assert tf.init(arch) == arch  # same request: no re-init


def test_refusals():
    with pytest.raises(ValueError, match="arch='tpu' is unknown"):
        tf.init("tpu")
    with pytest.raises(ValueError, match="precision='f16' is unknown"):
        tf.init("cpu", "f16")
    with pytest.raises(ValueError, match="precision='f64' is not available on Metal"):
        tf.init("metal", "f64")
    other = "vulkan" if runtime.arch() != "vulkan" else "cpu"
    with pytest.raises(RuntimeError, match="one process runs one backend"):
        tf.init(other)


def test_environment_sets_the_default():
    r = run_python("import taichi_fluids as tf; print(tf.init())", env={"TAICHI_FLUIDS_ARCH": "cpu"})
    assert r.stdout.strip().splitlines()[-1] == "cpu", r.stderr
    if not vulkan_available():
        pytest.skip("no Vulkan device on this machine (install mesa-vulkan-drivers)")
    r = run_python(
        "import taichi_fluids as tf; print(tf.init(precision='f64'))", env={"TAICHI_FLUIDS_ARCH": "vulkan"}
    )
    assert r.stdout.strip().splitlines()[-1] == "vulkan", r.stderr


def test_fallback_is_reported():
    """CUDA is missing on a machine without an NVIDIA driver: Taichi falls back to the
    CPU, and init says so instead of pretending."""
    r = run_python("import taichi_fluids as tf; print(tf.init('cuda'))")
    last = r.stdout.strip().splitlines()[-1]
    if last == "cuda":
        pytest.skip("this machine has CUDA")
    assert last == "cpu"
    assert "asked for arch='cuda', but Taichi runs on 'cpu'" in r.stdout
