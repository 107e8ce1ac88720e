"""Static import graph of the ``pipeline`` package, for the tests of stage deps and cycles.

Every ``import``/``from … import`` of a ``pipeline`` module counts, also inside functions (a
lazy import runs when its code path does), except under ``if TYPE_CHECKING:``.
"""

from __future__ import annotations

import ast
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def module_file(module: str) -> Path | None:
    p = ROOT / Path(*module.split("."))
    if (p / "__init__.py").is_file():
        return p / "__init__.py"
    if p.with_suffix(".py").is_file():
        return p.with_suffix(".py")
    return None


def all_modules() -> list[str]:
    out = []
    for f in sorted((ROOT / "pipeline").rglob("*.py")):
        parts = list(f.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out.append(".".join(parts))
    return out


def _type_checking_lines(tree: ast.AST) -> set[int]:
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                lines.update(range(child.lineno, (child.end_lineno or child.lineno) + 1))
    return lines


@cache
def direct_imports(module: str, top_level_only: bool = False) -> frozenset[str]:
    """The pipeline modules ``module`` names in its imports (a ``from`` of a submodule is the submodule).

    ``top_level_only``: the imports at module level only, not those inside functions.
    """
    f = module_file(module)
    assert f is not None, module
    tree = ast.parse(f.read_text())
    skip = _type_checking_lines(tree)
    package = module if f.name == "__init__.py" else module.rsplit(".", 1)[0]
    out: set[str] = set()
    for node in tree.body if top_level_only else ast.walk(tree):
        if getattr(node, "lineno", None) in skip:
            continue
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.split(".")[0] == "pipeline")
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "pipeline":
                continue
            subs = [f"{target}.{a.name}" for a in node.names if module_file(f"{target}.{a.name}")]
            out.update(subs)
            if len(subs) < len(node.names):
                out.add(target)
    return frozenset(m for m in out if module_file(m) is not None)


def closure(modules: set[str] | list[str], shallow: frozenset[str] = frozenset()) -> set[str]:
    """Every pipeline module that importing ``modules`` may run, parent packages included.

    For the ``shallow`` modules only their module-level imports count (the CLI imports each
    command's stage inside that command).
    """
    seen: set[str] = set()
    todo = list(modules)
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        parts = m.split(".")
        todo += [".".join(parts[:i]) for i in range(1, len(parts))]  # parents run first
        todo += direct_imports(m, top_level_only=m in shallow)
    return seen


def cycles() -> list[list[str]]:
    """Import cycles among pipeline modules (strongly connected components of size > 1, or self-loops)."""
    graph = {m: sorted(direct_imports(m)) for m in all_modules()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:  # Tarjan's algorithm
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, []):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, []):
                found.append(sorted(comp))

    for m in graph:
        if m not in index:
            visit(m)
    return found
