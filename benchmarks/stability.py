"""Stability maps (``taichi_fluids.studies.stability``): the lattice over τ - ½, density
ratio and surface tension for BGK, TRT and central moments and both formulations (pressure, density); the
demo's falling drop over density ratio and resolution (Cahn-Hilliard; Allen-Cahn at ratio
1000 with equal and air-like viscosities); the drop splashing on a film at ratio 1000 over
Reynolds and Weber numbers; the capillary wave over a
forced time step (σ/ρ̄ in lattice units) and the mobility at 64 and 128 cells per
wavelength for BGK, TRT and central moments; particles over density
ratio and the time-step factor for the three formulations. Each point: refused
up front or not, stable or not. Writes ``stability.json``, ``stability.md`` and
``stability_<map>.png`` under
``--out`` (default benchmarks/results).

    python benchmarks/stability.py [--only lbm|fall|wave|sph] [--arch cuda]

``--only`` runs that map again and keeps the others from the latest ``stability.json``;
``--only lbm --collision C --formulation F --ratio R`` (each repeatable) runs only
those lattice points again and ``--only fall --phase P`` only those falls, keeping the rest.
"""

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import taichi_fluids as tf
from taichi_fluids.studies import stability

RESULTS = Path(__file__).resolve().parent / "results"

MARKS = {  # (refused, stable): marker, colour, label
    (False, True): ("o", "tab:green", "accepted, stable"),
    (True, False): ("x", "0.45", "refused, unstable"),
    (False, False): ("X", "tab:red", "accepted, unstable"),
    (True, True): ("o", "tab:orange", "refused, stable"),
}


MAPS = {  # name: (run, title, row input, its label, column input, its label, panel of a point)
    "lbm": (
        stability.lattice_map,
        "Lattice: a drop in a shear flow",
        "ratio",
        "density ratio",
        "tau_excess",
        "τ - ½",
        lambda p: f"{p.inputs['collision'].upper()}, {p.inputs['formulation']}, σ = {p.inputs['sigma']:g}",
    ),
    "fall": (
        stability.falling_map,
        "Lattice: the demo's drop falling onto its wedge, the solver's time step and collision",
        "ratio",
        "density ratio",
        "resolution",
        "cells across",
        lambda p: f"{p.inputs['phase_equation']}, ν_light/ν_drop = {p.inputs['viscosity_ratio']:g}",
    ),
    "splash": (
        stability.splash_map,
        "Lattice: a drop splashing on a film at density ratio 1000 (Allen-Cahn)",
        "re",
        "Reynolds number",
        "we",
        "Weber number",
        lambda p: f"{p.inputs['resolution']} cells per D, {p.inputs['collision']}, {p.inputs['formulation']}",
    ),
    "wave": (
        stability.wave_map,
        "Lattice: the capillary wave with a forced time step and mobility",
        "growth",
        "mobility growth g = M λ_g(2β + κλ_μ)",
        "sigma",
        "σ/ρ̄ (lattice units)",
        lambda p: f"{p.inputs['collision'].upper()}, {p.inputs['resolution']} cells per wavelength",
    ),
    "sph": (
        stability.particle_map,
        "Particles: the two-layer tank",
        "ratio",
        "density ratio",
        "dt_factor",
        "time-step factor",
        lambda p: p.inputs["formulation"].upper(),
    ),
}


def table(points, rows, columns, panel):
    """A markdown table per panel: rows × columns of S (stable) / U (unstable),
    refused ones in brackets."""
    lines = []
    for key in sorted({panel(p) for p in points}, key=str):
        mine = [p for p in points if panel(p) == key]
        cols = sorted({columns(p) for p in mine})
        lines += [
            f"**{key}**",
            "",
            "| | " + " | ".join(f"{c:g}" for c in cols) + " |",
            "|---" * (len(cols) + 1) + "|",
        ]
        for r in sorted({rows(p) for p in mine}):
            cells = []
            for c in cols:
                [p] = [p for p in mine if rows(p) == r and columns(p) == c]
                mark = "S" if p.stable else "U"
                cells.append(f"({mark})" if p.refused else mark)
            lines.append(f"| {r:g} | " + " | ".join(cells) + " |")
        lines.append("")
    return lines


def plot(points, path, x, y, panel, xlabel, ylabel):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = sorted({panel(p) for p in points}, key=str)
    cols = min(3, len(keys))
    rows = -(-len(keys) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(max(3.3 * cols, 6.6), 2.8 * rows), dpi=100, squeeze=False)
    for ax, key in zip(axes.flat, keys):
        for (refused, stable), (marker, color, label) in MARKS.items():
            mine = [
                p
                for p in points
                if panel(p) == key and (p.refused is not None) == refused and p.stable == stable
            ]
            ax.scatter([x(p) for p in mine], [y(p) for p in mine], marker=marker, c=color, s=40, label=label)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ticks = sorted({x(p) for p in points if panel(p) == key})
        ax.set_xticks(ticks, [f"{t:g}" for t in ticks], fontsize=7)
        ax.minorticks_off()
        ax.set_title(str(key), fontsize=9)
        ax.set_xlabel(xlabel, fontsize=8)
        ax.set_ylabel(ylabel, fontsize=8)
    for ax in list(axes.flat)[len(keys) :]:
        ax.axis("off")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.savefig(path)
    plt.close(fig)


KEYS = {  # name: (the inputs that tell its points apart, their order)
    "lbm": (("tau_excess", "ratio", "sigma", "collision", "formulation"), stability.lattice_inputs),
    "fall": (("ratio", "resolution", "phase_equation", "viscosity_ratio"), stability.falling_inputs),
}


def merged(name, earlier, fresh):
    """The map ``name``'s points in its order: ``fresh`` where they were run again, the
    ``earlier`` ones (as stored) elsewhere; points in neither are left out, and said."""
    names, order = KEYS[name]

    def key(inputs):
        return tuple(inputs[k] for k in names)

    points = {key(p["inputs"]): stability.Point(**p) for p in earlier}
    points.update({key(p.inputs): p for p in fresh})
    missing = [k for k in order() if k not in points]
    if missing:
        print(f"the {name} map lacks {len(missing)} points (e.g. {missing[0]}): run them too")
    return [points[k] for k in order() if k in points]


def selects(name, args):
    """Whether the command line picks some of the map ``name``'s points to run again."""
    return bool({"lbm": args.collision or args.formulation or args.ratio, "fall": args.phase}.get(name))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=tuple(MAPS), default=None)
    ap.add_argument("--collision", action="append", choices=stability.COLLISIONS)
    ap.add_argument("--formulation", action="append", choices=stability.LATTICE_FORMULATIONS)
    ap.add_argument("--ratio", action="append", type=float, choices=stability.RATIOS)
    ap.add_argument("--phase", action="append", choices=stability.FALL_PHASES)
    ap.add_argument("--arch", default=None)
    ap.add_argument("--out", default=str(RESULTS))
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tf.init(args.arch, quiet=True)
    earlier = (
        json.loads((out / "stability.json").read_text())
        if args.only and (out / "stability.json").exists()
        else {}
    )
    maps, lines = {}, ["Stability maps: S stable, U unstable, (…) refused up front.", ""]
    for name, (run, title, row, row_label, column, label, panel) in MAPS.items():
        if args.only == name and selects(name, args):
            t0 = time.perf_counter()
            fresh = (
                stability.falling_map(args.phase)
                if name == "fall"
                else stability.lattice_map(
                    args.collision or stability.COLLISIONS,
                    args.formulation or stability.LATTICE_FORMULATIONS,
                    args.ratio or stability.RATIOS,
                )
            )
            print(f"{name} map: {len(fresh)} points in {time.perf_counter() - t0:.0f} s")
            points = maps[name] = merged(name, earlier.get(name, []), fresh)
        elif args.only in (None, name):
            t0 = time.perf_counter()
            points = maps[name] = run()
            print(f"{name} map: {len(points)} points in {time.perf_counter() - t0:.0f} s")
        elif name in earlier:
            points = maps[name] = [stability.Point(**p) for p in earlier[name]]
        else:
            continue
        lines += [f"{title}, rows {row_label}, columns {label}", ""]
        lines += table(points, lambda p, r=row: p.inputs[r], lambda p, c=column: p.inputs[c], panel)
        plot(
            points,
            out / f"stability_{name}.png",
            lambda p, c=column: p.inputs[c],
            lambda p, r=row: p.inputs[r],
            panel,
            label,
            row_label,
        )
    for name, points in maps.items():
        wrong = [p for p in points if not p.agrees]
        lines.append(
            f"{name}: {len(points)} points, {len(wrong)} where the refusal and the run disagree"
            + "".join(
                f"\n- {p.inputs}: {'refused' if p.refused else 'accepted'}, "
                f"{'stable' if p.stable else 'unstable'} ({p.reason})"
                for p in wrong
            )
        )
    (out / "stability.md").write_text("\n".join(lines) + "\n")
    (out / "stability.json").write_text(
        json.dumps({k: [dataclasses.asdict(p) for p in v] for k, v in maps.items()}, indent=1)
    )
    print("\n".join(lines[-len(maps) :]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
