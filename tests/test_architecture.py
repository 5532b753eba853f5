"""The package's shape: imports go one way (no cycles, lazy imports included), kernels import no
orchestration, and no module reaches into another object's private fields."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def modules():
    """Installed module name -> source path (kernels/ is warpdem.kernels)."""
    out = {}
    for top, package in (("warpdem", "warpdem"), ("kernels", "warpdem.kernels")):
        for path in (ROOT / top).rglob("*.py"):
            parts = [p for p in path.relative_to(ROOT / top).with_suffix("").parts if p != "__init__"]
            out[".".join([package, *parts])] = path
    return out


MODULES = modules()


def imports(name, path):
    """Modules of the package that ``name`` imports anywhere in its source (lazy imports too)."""
    is_package = path.name == "__init__.py"
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name in MODULES)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_package else name.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            submodules = [f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in MODULES]
            if submodules:
                found.update(submodules)  # "from . import kernels" imports warpdem.kernels
            elif target in MODULES:
                found.add(target)
    found.discard(name)
    return found


GRAPH = {name: imports(name, path) for name, path in MODULES.items()}


def cycles(graph):
    state, stack, found = {}, [], []

    def visit(u):
        state[u] = "open"
        stack.append(u)
        for v in sorted(graph[u]):
            if state.get(v) == "open":
                found.append(stack[stack.index(v):] + [v])
            elif v not in state:
                visit(v)
        stack.pop()
        state[u] = "done"

    for u in sorted(graph):
        if u not in state:
            visit(u)
    return found


def test_imports_go_one_way():
    # a package's __init__ re-exporting its submodules is the one allowed back edge
    graph = {u: {v for v in deps if not (u.startswith(v + ".") and MODULES[v].name == "__init__.py")}
             for u, deps in GRAPH.items()}
    found = cycles(graph)
    assert not found, "import cycles: " + "; ".join(" -> ".join(c) for c in found)


def test_the_graph_is_real():
    """The checker sees the imports it should (so that the cycle test can fail)."""
    assert "warpdem.kernels.forces" in GRAPH["warpdem.integrator"]
    assert "warpdem.integrator" in GRAPH["warpdem.simulation"]
    assert "warpdem.contacts" in GRAPH["warpdem.simulation"]
    assert cycles({"a": {"b"}, "b": {"a"}}) == [["a", "b", "a"]]


def test_kernels_import_no_orchestration():
    for name, deps in GRAPH.items():
        if name.startswith("warpdem.kernels"):
            outside = {d for d in deps if not d.startswith("warpdem.kernels")}
            assert not outside, f"{name} imports {sorted(outside)}"


def test_no_module_reaches_into_private_fields():
    offenders = []
    for name, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__")
                    and not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"))
                    and not (isinstance(node.value, ast.Name) and node.value.id in ("wp", "np", "sys", "os"))):
                offenders.append(f"{name}:{node.lineno} .{node.attr}")
    assert not offenders, "private access: " + ", ".join(offenders)
