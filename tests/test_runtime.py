"""runtime.init: the one ti.init, the arch really used, refusals."""

import os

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
    with pytest.raises(tf.SceneError, match="one process runs one backend"):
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


def test_small_loops_run_serially_on_the_cpu(arch):
    """A loop under the thread pool's wake-up cost runs serially; a second of work runs
    parallel wherever there is more than one thread (and always on a GPU); a worker
    of ``pytest -n`` gets its share of the cores (conftest)."""
    import taichi as ti

    threads = ti.lang.impl.current_cfg().cpu_max_num_threads
    assert runtime.serial(10, 1e-9) == (arch == "cpu")
    assert runtime.serial(10**6, 1e-6) == (arch == "cpu" and threads == 1)
    # two threads: the break-even is DISPATCH_S / (1 - 1/(2 SPEEDUP)) of work, 600 µs
    assert round(runtime.DISPATCH_S / (1 - 1 / (2 * runtime.SPEEDUP)) * 1e6) == 600
    if "TI_CPU_MAX_NUM_THREADS" in os.environ and arch == "cpu":
        assert threads == int(os.environ["TI_CPU_MAX_NUM_THREADS"])
