"""Random scenes and options, valid and not (NaN, inf, negative, zero, huge, strings,
unknown names and options), built through the Python API and through TOML files:
each is refused with ``SceneError`` before any Taichi field is declared, or runs 50
steps with finite fields and every fluid's amount kept (exactly where the method
keeps an integer); a run that blows up fails the test, its scene printed by
hypothesis. Hypothesis draws them from a fixed seed (``derandomize``);
TAICHI_FLUIDS_FUZZ_EXAMPLES sets how many (default 100)."""

import math
import os
from collections import Counter

import numpy as np
import tomli_w
from helpers import declared_fields
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import taichi_fluids as tf

EXAMPLES = int(os.environ.get("TAICHI_FLUIDS_FUZZ_EXAMPLES", "100"))
STEPS = 50
NAMES = ("water", "oil", "air", "ink")
BAD = (math.nan, math.inf, -math.inf, -1.0, 0.0, 1e-300, 1e300, -1e300, "1000", True, [])


def maybe(valid):
    """``valid``, or one time in thirty a bad value in its place."""
    return st.integers(0, 29).flatmap(lambda k: st.sampled_from(BAD) if k == 0 else valid)


def between(lo, hi, log=False):
    if log:
        return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: 10.0**e)
    return st.floats(lo, hi)


@st.composite
def documents(draw):
    """A scene file's document (the keys of ``scenefile``) with its [run] table."""
    dim = draw(st.sampled_from((2, 2, 2, 2, 2, 3)))
    size = [draw(maybe(between(0.004, 0.02))) for _ in range(dim)]
    scale = min((s for s in size if isinstance(s, float) and 0 < s < 1), default=0.01)
    n = draw(st.integers(1, 3))
    names = list(draw(st.permutations(NAMES))[:n])
    if draw(st.integers(0, 15)) == 0:
        names[-1] = names[0]  # a repeated name
    fluids = [
        {
            "name": name,
            "density": draw(maybe(between(1.0, 2000.0, log=True))),
            "viscosity": draw(maybe(between(1e-6, 1e-4, log=True))),
        }
        for name in names
    ]
    pairs = []
    for i in range(n):
        for j in range(i + 1, n):
            if draw(st.booleans()):
                kind = {"immiscible": {"surface_tension": draw(maybe(between(1e-3, 0.08, log=True)))}}
            else:
                kind = {"miscible": {"diffusivity": draw(maybe(between(1e-10, 1e-7, log=True)))}}
            pairs.append({"fluids": [names[i], names[j]], **kind})

    def length(s):
        return s if isinstance(s, float) else 0.01

    def point(lo=0.2, hi=0.8):
        return [draw(maybe(between(lo, hi).map(lambda v, s=s: v * length(s)))) for s in size]

    def shape():
        if draw(st.booleans()):
            return {
                "sphere": {
                    "center": point(),
                    "radius": draw(maybe(between(0.08, 0.3).map(lambda v: v * scale))),
                }
            }
        lo = point(0.1, 0.45)
        return {
            "box": {
                "lo": lo,
                "hi": [v + draw(between(0.1, 0.4)) * scale if isinstance(v, float) else v for v in lo],
            }
        }

    doc = {"size": size, "fluids": fluids, "pairs": pairs}
    doc["regions"] = [
        {
            "fluid": draw(st.sampled_from(names[1:] + ["nobody"])) if draw(st.integers(0, 9)) == 0 else name,
            **shape(),
        }
        for name in names[1:]
    ]
    if draw(st.integers(0, 3)) == 0:
        doc["obstacles"] = [shape()]
    axes = "xyz"[:dim]
    doc["boundary"] = {
        a: draw(st.sampled_from(("periodic", "wall", "wall", "free_slip") * 4 + ("open",)))
        for a in axes
        if draw(st.booleans())
    }
    if draw(st.booleans()):
        doc["gravity"] = [0.0, draw(maybe(between(-20.0, 0.0)))] + [0.0] * (dim - 2)
    if draw(st.integers(0, 3)) == 0:
        doc["velocity"] = [draw(maybe(between(-0.01, 0.01))) for _ in range(dim)]
    if n > 1 and draw(st.integers(0, 3)) == 0:
        doc["contact_angles"] = {names[-1]: draw(maybe(between(30.0, 150.0)))}
    method = draw(st.sampled_from(("lbm", "lbm", "sph")))
    top = 40 if dim == 2 else 12
    options = {"resolution": draw(maybe(st.integers(8, top)))}
    if method == "lbm" and draw(st.integers(0, 3)) == 0:
        options["collision"] = draw(st.sampled_from(("bgk", "trt", "central", "bogus")))
    if method == "lbm" and n > 1 and draw(st.integers(0, 3)) == 0:
        options["interface_width"] = draw(maybe(between(2.0, 6.0)))
    if method == "sph" and draw(st.integers(0, 3)) == 0:
        options["support"] = draw(maybe(between(1.5, 3.0)))
    if draw(st.integers(0, 15)) == 0:
        options["colision"] = "trt"  # a misspelt option
    doc["run"] = {method: options}
    return doc


def api_scene(doc):
    """The document built with the Python API's constructors (no scene file)."""

    def shape(entry):
        return tf.Sphere(**entry["sphere"]) if "sphere" in entry else tf.Box(**entry["box"])

    pairs = {}
    for p in doc["pairs"]:
        kind = tf.Immiscible(**p["immiscible"]) if "immiscible" in p else tf.Miscible(**p["miscible"])
        pairs[tuple(p["fluids"])] = kind
    velocity = doc.get("velocity")
    return tf.Scene(
        size=doc["size"],
        fluids=[tf.Fluid(**f) for f in doc["fluids"]],
        pairs=pairs,
        regions=[tf.Region(r["fluid"], shape(r)) for r in doc["regions"]],
        obstacles=[shape(o) for o in doc.get("obstacles", [])],
        boundary=doc["boundary"],
        gravity=doc.get("gravity"),
        velocity=None if velocity is None else (lambda points: np.zeros_like(points) + np.asarray(velocity)),
        contact_angles=doc.get("contact_angles", {}),
    )


def kept(before, after):
    """Every fluid's amount kept: its integer exactly, else its mass to f32 round-off."""
    return before.keys() == after.keys() and all(
        (b.exact == a.exact) if b.exact is not None else math.isclose(b.mass, a.mass, rel_tol=1e-5)
        for b, a in ((before[k], after[k]) for k in before)
    )


def outcome(doc, via, path):
    """'refused' or 'ran', asserting what each must show."""
    ((method, options),) = doc["run"].items()
    with declared_fields() as declared:
        try:
            if via == "toml":
                path.write_text(tomli_w.dumps(doc))
                scene, run = tf.scenefile.load(path)
                options = run[method]
            else:
                scene = api_scene(doc)
            sim = tf.simulate(scene, method=method, verbose=False, **options)
        except tf.SceneError as e:
            assert str(e) and not sum(declared.values()), (str(e), dict(declared))
            return "refused"
    before = sim.amounts()
    sim.step(STEPS)
    sim.fields()  # finite, and each concentration within its bounds
    assert kept(before, sim.amounts()), (before, sim.amounts())
    return "ran"


def test_random_scenes_are_refused_before_allocation_or_run(tmp_path):
    seen = Counter()

    @settings(
        max_examples=EXAMPLES,
        derandomize=True,
        deadline=None,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(doc=documents(), via=st.sampled_from(("api", "toml")))
    def one(doc, via):
        seen[(outcome(doc, via, tmp_path / "scene.toml"), via)] += 1

    one()
    print(dict(seen))
    total = Counter()
    for (what, _), n in seen.items():
        total[what] += n
    assert sum(total.values()) >= EXAMPLES and EXAMPLES // 10 <= total["ran"] <= EXAMPLES * 9 // 10, seen
