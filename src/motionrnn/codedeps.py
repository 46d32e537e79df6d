"""Which of the package's files a module runs: its `import motionrnn...` statements followed
transitively (those inside functions too), read from the source without importing it. The
training fingerprint's code list is derived from it, and a test checks dvc.yaml's stage deps
against it."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
NAME = PACKAGE.name


def module_file(module: str) -> Path | None:
    """The file of ``motionrnn.a.b`` (a module or a package's __init__), None if there is none."""
    parts = module.split(".")
    if parts[0] != NAME:
        return None
    base = PACKAGE.joinpath(*parts[1:])
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def _imports(file: Path) -> set[str]:
    """The motionrnn modules ``file`` imports, with the packages along their paths (importing
    a.b.c runs a/__init__.py and a/b/__init__.py first)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(file.read_text(encoding="utf-8"), str(file))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)  # `from pkg import module`
    out = set()
    for name in names:
        parts = name.split(".")
        out.update(".".join(parts[:i]) for i in range(1, len(parts) + 1))
    return {n for n in out if n.split(".")[0] == NAME}


def import_closure(*modules: str) -> list[Path]:
    """Every package file that importing ``modules`` runs, sorted, relative to src/motionrnn."""
    seen: set[Path] = set()
    todo = [f for f in map(module_file, modules) if f is not None]
    if len(todo) != len(modules):
        raise ValueError(f"not all of {modules} are modules of {NAME}")
    while todo:
        file = todo.pop()
        if file in seen:
            continue
        seen.add(file)
        todo.extend(f for f in map(module_file, _imports(file)) if f is not None and f not in seen)
    return sorted(f.relative_to(PACKAGE) for f in seen)
