"""The ``taichi-fluids`` command: ``run`` simulates a scene file, ``info`` lists
the backends this machine can run."""

import argparse
import contextlib
import dataclasses
import math
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from . import scenefile
from .errors import SceneError, number, whole

PROBE = "import taichi_fluids as tf, sys; a = tf.init(sys.argv[1], sys.argv[2]); print('RESULT', a)"


def probe(arch, precision="f32"):
    """The backend Taichi really starts for ``arch`` (in a fresh process), or None."""
    r = subprocess.run(
        [sys.executable, "-c", PROBE, arch, precision], capture_output=True, text=True, timeout=120
    )
    lines = [line for line in r.stdout.splitlines() if line.startswith("RESULT ")]
    return lines[-1].split()[1] if r.returncode == 0 and lines else None


def info():
    from .runtime import VERSION, taichi_version

    print(f"taichi_fluids {VERSION} (Taichi {taichi_version()}, Python {sys.version.split()[0]})")
    for arch in ("cpu", "cuda", "vulkan", "metal"):
        used = probe(arch)
        if used != arch:
            print(f"  {arch:7} not available" + (f" (falls back to {used})" if used else ""))
            continue
        f64 = "f64" if probe(arch, "f64") == arch else "no f64"
        print(f"  {arch:7} available, f32, {f64}" + (", GGUI snapshots" if arch == "vulkan" else ""))


def run(args):
    """Simulate a scene file for its duration: a progress bar, snapshots and exports
    every ``--every`` steps, checkpoints (every ``--checkpoint-every`` steps, at the
    end, and on SIGINT/SIGTERM, after the block of steps under way) that
    ``--resume`` continues from bit for bit, a summary; a blow-up is reported with
    its place. A refused input, an unwritable ``--out`` or a damaged checkpoint ends
    it with one line and exit status 1."""
    try:
        return _run(args)
    except SceneError as e:
        sys.exit(f"taichi-fluids run: {args.scene}: {e}")
    except OSError as e:
        sys.exit(f"taichi-fluids run: {e.filename or args.out}: {e.strerror or e}")


def _run(args):
    import taichi as ti
    from tqdm import tqdm

    import taichi_fluids as tf

    from . import checkpoint

    try:
        scene, settings = tf.scenefile.load(args.scene)
    except tf.scenefile.SceneFileError as e:
        sys.exit(f"taichi-fluids run: {e}")
    method = args.method or ("lbm" if "lbm" in settings or "sph" not in settings else "sph")
    options = dict(settings.get(method, {}))
    if args.resolution is not None:
        options["resolution"] = args.resolution
    if args.spacing is not None:
        options["spacing"] = args.spacing
    if "resolution" not in options and "spacing" not in options:
        sys.exit(
            f"taichi-fluids run: {args.scene}: run.{method}: no resolution; add "
            f"{method} = {{ resolution = ... }} to [run] or pass --resolution"
        )
    duration = args.duration if args.duration is not None else settings.get("duration")
    if duration is None:
        sys.exit(
            f"taichi-fluids run: {args.scene}: run.duration: missing; add duration = ... (s) "
            "to [run] or pass --duration"
        )
    duration = number("run.duration", duration, "s", 0)
    camera = None
    if scene.dim == 3:
        framed = tf.render3d.Camera.framing(scene)
        camera = dataclasses.replace(
            framed, position=args.camera or framed.position, lookat=args.lookat or framed.lookat
        )
        try:
            camera.basis()
        except ValueError as e:
            sys.exit(f"taichi-fluids run: --camera/--lookat: {e}")
    elif args.camera or args.lookat:
        sys.exit(f"taichi-fluids run: --camera/--lookat: {args.scene} is a 2D scene; they set 3D views")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryFile(dir=out):  # unwritable: said before the solver is built
        pass
    arch = tf.init(args.arch)
    sim = tf.simulate(scene, method=method, **options)
    saved = out / "checkpoint.npz"
    if checkpoint.clean(saved):
        print(f"removed {saved}.tmp, a checkpoint whose writing was interrupted")
    meta = {"scene": tf.scenefile.content(args.scene), "method": method, "options": options}
    if args.resume:
        try:
            state, was, used, passed_over = checkpoint.latest(saved)
        except FileNotFoundError:
            sys.exit(f"taichi-fluids run: --resume: no checkpoint in {out}/; run without --resume first")
        except checkpoint.DamagedCheckpoint as e:
            sys.exit(f"taichi-fluids run: --resume: {e}; run without --resume, or into a new --out")
        if passed_over:
            print(f"{passed_over}; resuming from the previous checkpoint, {used}")
        if was != meta:
            sys.exit(
                f"taichi-fluids run: --resume: {used} was written for another scene, method "
                f"or options ({was['method']}, {was['options']}); pass the same ones, or a new --out"
            )
        sim.restore(state)
        print(f"resumed from {used} at step {sim.steps_done}, t = {sim.time:.4g} s")

    def save():
        tag, f = f"{sim.steps_done:07d}", sim.fields()
        tf.render.overview(sim, out, tag, f)
        if scene.dim == 3 and len(scene.fluids) > 1:
            tf.render3d.view(sim, out / f"view_{tag}.png", f, camera)
        tf.export.write(out / f"fields_{tag}.vtu", tf.export.mesh(sim, f))

    start = sim.amounts()
    wall, last = time.perf_counter(), sim.steps_done
    blocks = []  # (steps, seconds) of each block
    bar = tqdm(
        total=duration,
        unit="s",
        unit_scale=False,
        dynamic_ncols=True,
        bar_format="{l_bar}{bar}| {n:.4g}/{total:.4g} s simulated [{elapsed}<{remaining}{postfix}]",
    )
    with _stop_on_signals() as stop:
        try:
            while not sim.reached(duration):
                t0, n0 = time.perf_counter(), sim.steps_done
                sim.advance_to(duration, max_steps=args.every)
                ti.sync()
                blocks.append((sim.steps_done - n0, time.perf_counter() - t0))
                bar.update(min(sim.time, duration) - bar.n)
                bar.set_postfix_str(f"{_rate(blocks):.0f} steps/s")
                save()
                if stop or sim.steps_done - last >= args.checkpoint_every:
                    checkpoint.save(saved, sim, meta)
                    last = sim.steps_done
                if stop:
                    bar.close()
                    print(
                        f"stopped by signal {stop[0]} at step {sim.steps_done}, t = {sim.time:.4g} s; "
                        f"continue with --resume (checkpoint {saved})"
                    )
                    return 128 + stop[0]
        except tf.SimulationDiverged as e:
            bar.close()
            sys.exit(f"taichi-fluids run: {e}\nThe last checkpoint ({saved}, if any) is of a step before it.")
    bar.close()
    checkpoint.save(saved, sim, meta)
    if args.animate:
        frames = [sorted(out.glob(f"{kind}_*.png")) for kind in ("view", "fluids", "speed")]
        frames = next(f for f in frames + [[]] if f)
        if tf.render.animate(frames, out / "animation.gif"):
            print(f"animation of {len(frames)} frames: {out / 'animation.gif'}")
    print(
        f"{method} on {arch}: {sim.steps_done} steps to t = {sim.time:.4g} s, "
        f"{sim.points * _rate(blocks) / 1e6:.2f} {sim.RATE_UNIT}, wall time "
        f"{time.perf_counter() - wall:.1f} s; {_kept(start, sim.amounts())}; files in {out}/"
    )
    return 0


def _rate(blocks):
    """Steps per second over the blocks after the first (whose time is mostly the
    kernels' compilation), or over the first where it is the only one."""
    timed = blocks[1:] or blocks
    return sum(n for n, _ in timed) / max(sum(t for _, t in timed), 1e-12)


def _kept(start, end):
    """What became of the fluids' amounts: unchanged (each exact integer, or a single
    fluid's mass to 10⁻⁶), else each fluid's change."""

    def moved(a, b):
        return a.exact != b.exact if a.exact is not None else abs(b.mass - a.mass) > 1e-6 * a.mass

    changed = {name: end[name].mass - a.mass for name, a in start.items() if moved(a, end[name])}
    if not changed:
        return (
            "amounts unchanged" if all(a.exact is not None for a in start.values()) else "mass kept to 10⁻⁶"
        )
    return "amounts changed: " + ", ".join(f"{name} {d:+.3g} kg" for name, d in changed.items())


@contextlib.contextmanager
def _stop_on_signals():
    """A list that SIGINT and SIGTERM append their numbers to while the block runs
    (the handlers before it are put back after it)."""
    stop = []
    handlers = {
        signum: signal.signal(signum, lambda number, frame: stop.append(number))
        for signum in (signal.SIGINT, signal.SIGTERM)
    }
    try:
        yield stop
    finally:
        for signum, handler in handlers.items():
            signal.signal(signum, handler)


class _Parser(argparse.ArgumentParser):
    """argparse, its errors in one line (the program, the argument, what to pass) and
    exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: {message} (see --help)\n")


def _whole(low, what):
    """An argument type: a whole number of ``what``, at least ``low``."""

    def parse(text):
        try:
            return whole("", int(text), low)
        except (ValueError, SceneError):
            raise argparse.ArgumentTypeError(f"{text!r}: a whole number of {what}, at least {low}") from None

    return parse


def _positive(unit):
    """An argument type: a finite positive number in ``unit``."""

    def parse(text):
        try:
            return number("", float(text), unit, 0)
        except (ValueError, SceneError):
            raise argparse.ArgumentTypeError(f"{text!r}: a finite positive number ({unit})") from None

    return parse


def _point(text):
    """'x,y,z' in metres as a tuple of three floats."""
    try:
        point = tuple(float(v) for v in text.split(","))
    except ValueError:
        point = ()
    if len(point) != 3 or not all(math.isfinite(v) for v in point):
        raise argparse.ArgumentTypeError(f"{text!r}: give three numbers in metres, e.g. 0.05,0.04,0.1")
    return point


def main(argv=None):
    ap = _Parser(prog="taichi-fluids", description="Mixing fluids on Taichi.")
    sub = ap.add_subparsers(dest="command", required=True)
    sub.add_parser("info", help="version and the backends this machine runs (CUDA, Vulkan, f64)")
    sub.add_parser(
        "bench",
        add_help=False,
        help="speed against error of every validation case (benchmarks/speed_vs_error.py)",
    )
    r = sub.add_parser(
        "run",
        help=f"simulate a scene file (TOML), or a package scene by name ({', '.join(scenefile.BUILTIN)})",
    )
    r.add_argument("scene", help="the scene file, or a package scene's name")
    r.add_argument(
        "--method",
        choices=("lbm", "sph"),
        default=None,
        help="default: the first the file's [run] table configures",
    )
    r.add_argument("--arch", default=None, help="cpu, gpu, cuda, vulkan, metal")
    r.add_argument("--out", default="out/run", help="snapshots (PNG) and exports (VTU) go here")
    r.add_argument(
        "--every", type=_whole(1, "steps"), default=1000, help="steps between snapshots and exports"
    )
    r.add_argument(
        "--checkpoint-every",
        type=_whole(1, "steps"),
        default=10000,
        help="steps between checkpoints (OUT/checkpoint.npz; also at the end and on Ctrl-C)",
    )
    r.add_argument("--resume", action="store_true", help="continue from OUT/checkpoint.npz")
    r.add_argument("--animate", action="store_true", help="join the snapshots into OUT/animation.gif")
    r.add_argument(
        "--duration", type=_positive("s"), default=None, help="simulated seconds (default: run.duration)"
    )
    r.add_argument(
        "--resolution", type=_whole(2, "cells along x"), default=None, help="lattice cells along x"
    )
    r.add_argument("--spacing", type=_positive("m"), default=None, help="particle spacing, m")
    r.add_argument(
        "--camera",
        type=_point,
        default=None,
        metavar="X,Y,Z",
        help="3D views: the camera's position in m (default: framed on the domain)",
    )
    r.add_argument(
        "--lookat",
        type=_point,
        default=None,
        metavar="X,Y,Z",
        help="3D views: the point looked at in m (default: the domain's centre)",
    )
    args, rest = ap.parse_known_args(argv)
    if args.command == "bench":
        from .studies.speed_vs_error import main as bench

        return bench(rest)
    if rest:
        ap.error(f"unrecognized arguments: {' '.join(rest)}")
    if args.command == "info":
        info()
    elif args.command == "run":
        return run(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
