"""Checks a reader can do on the source tree (issue 18): import cycles, private names taken from other
files, file sizes.

    python tools/check_architecture.py            # report; exit 1 if a check fails
    python tools/check_architecture.py --max-lines 650

* **cycles**: the module import graph of ``swarm2d``, ``backends`` and ``neuro`` (every ``import``, also
  the ones inside functions, since a lazy import is still a dependency) must have no strongly connected
  component of more than one module. A package ``__init__`` re-exporting its submodules is not a cycle
  (imports of a package's own ``__init__`` from its submodules are ignored).
* **private imports**: ``from M import _x`` or ``M._x`` where ``M`` is another project module and
  ``_x`` is neither dunder nor a submodule.
* **sizes**: files of more than ``--max-lines`` lines (default 650, the issue's "about 600").
"""

from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("swarm2d", "backends", "neuro")


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _resolve(name: str, level: int, current: str, is_pkg: bool) -> str:
    if level == 0:
        return name
    base = current.split(".") if is_pkg else current.split(".")[:-1]
    base = base[: len(base) - (level - 1)] if level > 1 else base
    return ".".join([*base, name] if name else base)


def _owner(name: str, modules: dict) -> str | None:
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def analyse(max_lines: int):
    modules = _modules()
    edges: dict[str, set[str]] = {m: set() for m in modules}
    private: list[str] = []
    sizes: list[str] = []
    for mod, path in modules.items():
        src = path.read_text()
        n = src.count("\n")
        if n > max_lines:
            sizes.append(f"{path.relative_to(ROOT)}: {n} lines")
        tree = ast.parse(src)
        is_pkg = path.name == "__init__.py"
        aliases: dict[str, str] = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for a in node.names:
                    target = _owner(a.name, modules)
                    if target:
                        edges[mod].add(target)
                        top = a.name.split(".")[0]
                        aliases[a.asname or top] = a.name if a.asname else top
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(node.module or "", node.level, mod, is_pkg)
                for a in node.names:
                    full = f"{base}.{a.name}"
                    if full in modules:
                        edges[mod].add(full)
                        aliases[a.asname or a.name] = full
                        continue
                    target = _owner(base, modules)
                    if target is None:
                        continue
                    edges[mod].add(target)
                    if a.name.startswith("_") and not a.name.startswith("__") and target != mod:
                        private.append(f"{path.relative_to(ROOT)}:{node.lineno}: from {base} import {a.name}")
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in aliases and node.attr.startswith("_")
                    and not node.attr.startswith("__")):
                target = aliases[node.value.id]
                if target in modules and target != mod and f"{target}.{node.attr}" not in modules:
                    private.append(f"{path.relative_to(ROOT)}:{node.lineno}: {node.value.id}.{node.attr}")
    # a package's submodules importing the package itself (its __init__) are not a dependency cycle
    for mod in edges:
        edges[mod] = {t for t in edges[mod] if t != mod and not mod.startswith(t + ".")}
    return modules, edges, private, sizes


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def strong(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                strong(w)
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

    sys.setrecursionlimit(10000)
    for v in sorted(edges):
        if v not in index:
            strong(v)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-lines", type=int, default=650)
    args = ap.parse_args(argv)
    modules, edges, private, sizes = analyse(args.max_lines)
    cycles = _cycles(edges)
    # packages-level layering: backends and neuro never import swarm2d
    layering = [f"{m} imports {t}" for m, ts in edges.items() for t in ts
                if m.split(".")[0] in ("backends", "neuro") and t.split(".")[0] == "swarm2d"]
    print(f"{len(modules)} modules")
    for title, rows in (("import cycles", [" <-> ".join(c) for c in cycles]),
                        ("backends/neuro importing swarm2d", layering),
                        ("private names from other files", private),
                        (f"files over {args.max_lines} lines", sizes)):
        print(f"{title}: {len(rows)}")
        for r in rows:
            print(f"  {r}")
    return 1 if (cycles or layering or private or sizes) else 0


if __name__ == "__main__":
    raise SystemExit(main())
