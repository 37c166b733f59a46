"""One Taichi backend per test session: ``--arch cpu`` (default) or ``--arch vulkan``
for the portability pass (``--arch cuda`` on a GPU machine)."""

import pytest


def pytest_addoption(parser):
    parser.addoption("--arch", default="cpu", help="Taichi backend for this session")


def pytest_configure(config):
    config.addinivalue_line("markers", "portable: runs in the portability pass on every backend")
    config.addinivalue_line("markers", "slow: longer runs (still part of CI)")


@pytest.fixture(scope="session", autouse=True)
def arch(request):
    import taichi_fluids as tf

    wanted = request.config.getoption("--arch")
    used = tf.init(wanted)
    if wanted != "gpu" and used != wanted:
        pytest.exit(
            f"--arch {wanted} asked for, but Taichi runs on {used}: the backend is missing", returncode=1
        )
    return used
