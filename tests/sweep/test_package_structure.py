"""The package's shape, read from its source (no import): short functions, one-way imports.

- No function (or method) of ``src/rodfall`` over :data:`MAX_LINES` lines, from its
  ``def`` to its last line, docstring included; no kernel (``rodfall._kernels``) with
  more than :data:`MAX_KERNEL_ARGS` arguments (their state travels packed: records,
  NamedTuples of arrays, tuples of scalars).
- No import cycle among the package's modules, counting the imports inside functions
  (those under ``if TYPE_CHECKING:`` do not run and are not counted); ``rodfall``'s own
  lazy subpackages (``importlib`` on attribute access) are no import statement.
- ``rodfall.sweep`` imports nothing of ``rodfall.figures`` (the figures' needs reach the
  export as data), and the engine nothing of the analysis.
- No private name (``_x``, not a dunder) imported from another module.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src"
PACKAGE = SRC / "rodfall"
MAX_LINES = 120
MAX_KERNEL_ARGS = 12


def _modules() -> dict[str, Path]:
    """Module name -> file, for every module of the package."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py"


def _type_checking_lines(tree: ast.AST) -> set[int]:
    """Lines of the ``if TYPE_CHECKING:`` blocks."""
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                lines.update(range(child.lineno, (child.end_lineno or child.lineno) + 1))
    return lines


def _imports(name: str) -> list[tuple[str, list[str], int]]:
    """``(module imported, names taken from it, line)`` of every import statement that runs
    (top level or in a function), package-internal ones only, resolved to modules."""
    tree = ast.parse(MODULES[name].read_text(encoding="utf-8"))
    skip = _type_checking_lines(tree)
    base = name if _is_package(name) else name.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if getattr(node, "lineno", 0) in skip:
            continue
        if isinstance(node, ast.Import):
            found += [(a.name, [], node.lineno) for a in node.names
                      if a.name.split(".")[0] == "rodfall"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parent = base.split(".")
                parent = parent[:len(parent) - node.level + 1]
                target = ".".join([*parent, *([node.module] if node.module else [])])
            else:
                target = node.module or ""
            if target.split(".")[0] != "rodfall":
                continue
            names = [a.name for a in node.names]
            subs = [f"{target}.{n}" for n in names if f"{target}.{n}" in MODULES]
            found += [(s, [], node.lineno) for s in subs]
            rest = [n for n in names if f"{target}.{n}" not in MODULES]
            if rest or not subs:
                found.append((target, rest, node.lineno))
    return found


def _graph() -> dict[str, set[str]]:
    return {m: {t for t, _, _ in _imports(m) if t in MODULES and t != m} for m in MODULES}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_function_is_longer_than_120_lines():
    long = []
    for name, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = (node.end_lineno or node.lineno) - node.lineno + 1
                if n > MAX_LINES:
                    long.append(f"{name}.{node.name} ({n} lines, line {node.lineno})")
    assert not long, f"functions over {MAX_LINES} lines: {long}"


def _n_args(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    a = node.args
    return (len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs) + (a.vararg is not None)
            + (a.kwarg is not None))


def test_no_kernel_takes_more_than_12_arguments():
    many = []
    for name, path in MODULES.items():
        if not name.startswith("rodfall._kernels"):
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
                    and _n_args(node) > MAX_KERNEL_ARGS):
                many.append(f"{name}.{node.name} ({_n_args(node)} arguments)")
    assert not many, f"kernels with more than {MAX_KERNEL_ARGS} arguments: {many}"


def test_the_argument_count_counts_every_kind_of_argument():
    (node,) = ast.parse("def f(a, /, b, *c, d, e=1, **f): pass").body
    assert isinstance(node, ast.FunctionDef)
    assert _n_args(node) == 6


def test_no_import_cycle_among_the_modules():
    assert not _cycles(_graph())


def test_the_cycle_finder_finds_cycles():
    # the check above could not fail if the graph were empty or the finder blind
    graph = _graph()
    assert sum(map(len, graph.values())) > 100
    assert "rodfall.sweep.campaign" in graph["rodfall.sweep.export_read"]
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_imports_run_one_way_between_layers():
    graph = _graph()
    sweep_to_figures = [(m, t) for m, ts in graph.items() if m.startswith("rodfall.sweep")
                        for t in ts if t.startswith("rodfall.figures")]
    assert not sweep_to_figures
    engine = [m for m in MODULES if m in ("rodfall.engine", "rodfall.batch", "rodfall.params",
                                          "rodfall.start", "rodfall.obstacles")
              or m.startswith("rodfall._kernels")]
    assert not [(m, t) for m in engine for t in graph[m] if t.startswith("rodfall.analysis")]


def test_no_private_name_is_imported_from_another_module():
    private = [f"{m}:{line} imports {n} from {t}" for m in MODULES
               for t, names, line in _imports(m) for n in names
               if n.startswith("_") and not (n.startswith("__") and n.endswith("__"))]
    assert not private
