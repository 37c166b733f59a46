"""The ``taichi-fluids`` command: ``info`` lists the backends this machine can run."""
import argparse
import subprocess
import sys

PROBE = ("import taichi_fluids as tf, sys; a = tf.init(sys.argv[1], sys.argv[2]); "
         "print('RESULT', a)")


def taichi_version():
    import taichi as ti
    v = ti.__version__
    return ".".join(map(str, v)) if isinstance(v, tuple) else str(v)


def probe(arch, precision="f32"):
    """The backend Taichi really starts for ``arch`` (in a fresh process), or None."""
    r = subprocess.run([sys.executable, "-c", PROBE, arch, precision], capture_output=True,
                       text=True, timeout=120)
    lines = [l for l in r.stdout.splitlines() if l.startswith("RESULT ")]
    return lines[-1].split()[1] if r.returncode == 0 and lines else None


def info():
    from . import __version__
    print(f"taichi_fluids {__version__} (Taichi {taichi_version()}, Python {sys.version.split()[0]})")
    for arch in ("cpu", "cuda", "vulkan", "metal"):
        used = probe(arch)
        if used != arch:
            print(f"  {arch:7} not available" + (f" (falls back to {used})" if used else ""))
            continue
        f64 = "f64" if probe(arch, "f64") == arch else "no f64"
        print(f"  {arch:7} available, f32, {f64}" + (", GGUI snapshots" if arch == "vulkan" else ""))


def main(argv=None):
    ap = argparse.ArgumentParser(prog="taichi-fluids", description="Mixing fluids on Taichi.")
    sub = ap.add_subparsers(dest="command", required=True)
    sub.add_parser("info", help="version and the backends this machine runs (CUDA, Vulkan, f64)")
    args = ap.parse_args(argv)
    if args.command == "info":
        info()
    return 0


if __name__ == "__main__":
    sys.exit(main())
