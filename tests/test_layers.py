"""The package's layers read bottom-up: no module imports one of a higher layer
(read from the source, so lazy imports inside functions count too)."""

import ast
from pathlib import Path

import taichi_fluids

PACKAGE = Path(taichi_fluids.__file__).parent
LAYERS = [  # bottom-up; a module may import its own layer and those below
    {"errors", "runtime", "memory"},
    {"scene", "shapes", "physics", "scenefile"},
    {"simulation"},
    {"lbm", "sph"},
    {"render", "render3d", "export", "analysis", "checkpoint"},
    {"studies"},
    {"cli"},  # taichi-fluids run | bench (a study) | info
]


def layer_of(module):
    """The layer of ``taichi_fluids.<module>`` (its first component)."""
    return next(k for k, names in enumerate(LAYERS) if module.split(".")[0] in names)


def imports(path):
    """The taichi_fluids modules that the file at ``path`` imports, relative to the package."""
    package = path.relative_to(PACKAGE).parent.parts
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join(base + tuple(filter(None, [node.module])))
            elif (node.module or "").startswith("taichi_fluids"):
                target = node.module[len("taichi_fluids") + 1 :]
            else:
                continue
            out |= {f"{target}.{a.name}".strip(".") if not target else target for a in node.names}
        elif isinstance(node, ast.Import):
            out |= {
                a.name[len("taichi_fluids") + 1 :] for a in node.names if a.name.startswith("taichi_fluids.")
            }
    return {m for m in out if m}


def test_no_module_imports_a_higher_layer():
    upward = []
    for path in sorted(PACKAGE.rglob("*.py")):
        module = ".".join(path.relative_to(PACKAGE).with_suffix("").parts)
        if module == "__init__":
            continue  # the package's face: it offers every layer
        own = layer_of(module)
        for target in imports(path):
            if target and target.split(".")[0] != "__init__" and layer_of(target) > own:
                upward.append((module, target))
    assert not upward, upward


def test_the_library_never_imports_the_studies():
    """Only the command line (``bench``) reaches the studies."""
    users = [
        str(p.relative_to(PACKAGE))
        for p in PACKAGE.rglob("*.py")
        if "studies" not in p.parts
        and p.name != "cli.py"
        and any(t.startswith("studies") for t in imports(p))
    ]
    assert not users, users
