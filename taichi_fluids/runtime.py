"""The one place that calls ``ti.init``.

``init(arch, precision)`` starts Taichi on the requested backend, reports the
backend really in use (``ti.gpu`` and unavailable backends fall back to the CPU
silently inside Taichi) and refuses f64 where the backend cannot do it.
``TAICHI_FLUIDS_ARCH`` sets the default backend when ``arch`` is not given.
``serial`` says whether a loop is too small for the CPU backend's thread pool.
"""

import os

import taichi as ti

from .errors import SceneError

VERSION = "0.2.0"  # the package's version (pyproject.toml reads it here)

ARCHES = {"cpu": ti.cpu, "gpu": ti.gpu, "cuda": ti.cuda, "vulkan": ti.vulkan, "metal": ti.metal}
PRECISIONS = {"f32": ti.f32, "f64": ti.f64}

_state = {}


def init(arch=None, precision="f32", quiet=True, **taichi_options):
    """Start Taichi once per process; return the name of the backend in use.

    A second call with the same request returns the backend already in use; a
    different request is refused, since Taichi fields do not survive a re-init.
    """
    arch = (arch or os.environ.get("TAICHI_FLUIDS_ARCH") or "cpu").lower()
    if arch not in ARCHES:
        raise SceneError(
            f"arch={arch!r} is unknown; choose one of {sorted(ARCHES)} (or set TAICHI_FLUIDS_ARCH)"
        )
    if precision not in PRECISIONS:
        raise SceneError(f"precision={precision!r} is unknown; choose 'f32' or 'f64'")
    if precision == "f64" and arch == "metal":
        raise SceneError(
            "precision='f64' is not available on Metal; use precision='f32' or arch='cpu'/'cuda'"
        )
    request = (arch, precision)
    if _state:
        if _state["request"] != request:
            raise SceneError(
                f"Taichi already runs with arch={_state['request'][0]!r}, "
                f"precision={_state['request'][1]!r}; one process runs one "
                "backend: start a new process for another"
            )
        return _state["arch"]
    ti.init(
        arch=ARCHES[arch],
        default_fp=PRECISIONS[precision],
        default_ip=ti.i32,
        log_level=ti.WARN if quiet else ti.INFO,
        **{"offline_cache": True, **taichi_options},
    )
    used = _arch_name(ti.lang.impl.current_cfg().arch)
    if arch not in ("gpu", used):
        print(
            f"taichi_fluids: asked for arch={arch!r}, but Taichi runs on {used!r} "
            f"(the {arch} backend is not available on this machine)"
        )
    if precision == "f64" and used == "vulkan" and not _vulkan_has_f64():
        raise SceneError(
            "precision='f64' needs shaderFloat64, which this Vulkan device lacks; "
            "use precision='f32', or arch='cpu'/'cuda'"
        )
    _state.update(request=request, arch=used, precision=precision)
    return used


def taichi_version():
    """Taichi's version as a string."""
    v = ti.__version__
    return ".".join(map(str, v)) if isinstance(v, tuple) else str(v)


def _arch_name(arch):
    name = arch.name
    return {"x64": "cpu", "arm64": "cpu"}.get(name, name)


def _vulkan_has_f64():
    """Probe the device: a value that only f64 can hold must survive a kernel."""
    x = ti.field(ti.f64, shape=())
    try:

        @ti.kernel
        def probe():
            x[None] = 1.0 + 1e-12

        probe()
        return x[None] != 1.0
    except RuntimeError:
        return False


def arch():
    """Name of the backend in use ('cpu', 'cuda', 'vulkan', 'metal'); None before init."""
    return _state.get("arch")


def precision():
    """'f32' or 'f64' as passed to init; None before init."""
    return _state.get("precision")


def real():
    """The Taichi float type of this run."""
    return PRECISIONS[_state.get("precision", "f32")]


DISPATCH_S = 100e-6  # what a parallel loop of Taichi's CPU backend costs beyond a serial one
SPEEDUP = 0.6  # a parallel loop's speed-up per thread on the CPU backend
CPU_RUN = 512  # the fewest iterations of a parallel loop that Taichi's CPU backend gives a thread


def cpu_slots():
    """Iterations a top-level loop needs on Taichi's CPU backend for all its threads to
    share it: the backend cuts a parallel range-for into one contiguous run per thread
    of at least CPU_RUN iterations (its ``make_cpu_multithreaded_range_for`` pass), so
    a loop of CPU_RUN or fewer, such as the 512 rows of a 512² grid, runs on one
    thread. ``slot_rows`` spreads rows over this many slots."""
    return CPU_RUN * ti.lang.impl.current_cfg().cpu_max_num_threads


@ti.func
def slot_rows(s, rows):
    """The rows [⌈s·rows/S⌉, ⌈(s+1)·rows/S⌉) of slot s of S = ``cpu_slots()``: a loop
    over the S slots sweeps every row once, and every thread gets rows."""
    slots = ti.static(cpu_slots())
    return ti.i32((ti.i64(s) * rows + slots - 1) // slots), ti.i32(
        (ti.i64(s + 1) * rows + slots - 1) // slots
    )


def serial(items, seconds_each):
    """Whether a loop of ``items`` iterations of about ``seconds_each`` on one core
    runs faster serially on Taichi's CPU backend, where each parallel loop wakes the
    thread pool (DISPATCH_S) and T threads run it about SPEEDUP·T times as fast
    (docs/performance.md): always with one thread, below DISPATCH_S / (1 - 1/(SPEEDUP·T))
    of work with more; never on a GPU. For ``ti.loop_config(serialize=...)``: the
    loop computes the same values (bit for bit with ``fast_math=False``)."""
    cfg = ti.lang.impl.current_cfg()
    if cfg.arch not in (ti.x64, ti.arm64):
        return False
    gain = 1 - 1 / (SPEEDUP * cfg.cpu_max_num_threads)
    return gain <= 0 or items * seconds_each * gain < DISPATCH_S


@ti.func
def finite(x):
    """Whether the float x (of the run's precision) is neither infinite nor NaN, read
    from its exponent bits: fast math lets the compiler assume no NaN and fold x == x."""
    ok = True
    if ti.static(real() == ti.f64):
        ok = (ti.bit_cast(x, ti.u64) & ti.u64(0x7FF0000000000000)) != ti.u64(0x7FF0000000000000)
    else:
        ok = (ti.bit_cast(x, ti.u32) & ti.u32(0x7F800000)) != ti.u32(0x7F800000)
    return ok


def graph(calls):
    """The kernel calls ``calls`` ((kernel, arguments) each; the arguments
    ``ti.graph.Arg`` symbols) recorded as one compute graph, whose ``run({name:
    value})`` replays them from C++: a cheaper call from Python than the kernels' own."""
    builder = ti.graph.GraphBuilder()
    for kernel, args in calls:
        builder.dispatch(kernel, *args)
    return builder.compile()


def require():
    """Initialise with the defaults if nobody did yet; return the backend in use."""
    return _state.get("arch") or init()
