"""Which of the package's files a module runs: its `import motionrnn...` statements followed
transitively (those inside functions too), read from the source without importing it. The
training fingerprint's code list is derived from it, and a test checks dvc.yaml's stage deps
against it."""

from __future__ import annotations

import ast
import re
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1]  # src/motionrnn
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


def stage_modules(cmd: str) -> list[str]:
    """The modules a stage's command runs (`python -m MODULE`)."""
    return re.findall(r"python -m (\S+)", cmd)


def code_deps(modules: list[str]) -> list[str]:
    """dvc.yaml's code deps of a command running ``modules``: every file of their import closure,
    a folder where the closure holds every file of it (shorter, and as exact)."""
    files = set(import_closure(*modules))
    folders = {f.parent for f in files if f.parent != Path(".")}
    whole = {d for d in folders if set(_package_files(d)) <= files}
    whole = {d for d in whole if not any(p in whole for p in d.parents)}  # the outermost whole folder
    deps = {f"src/{NAME}/{d.as_posix()}" for d in whole}
    deps |= {f"src/{NAME}/{f.as_posix()}" for f in files if not any(p in whole for p in f.parents)}
    return sorted(deps)


def _package_files(folder: Path) -> list[Path]:
    return [f.relative_to(PACKAGE) for f in (PACKAGE / folder).rglob("*.py") if "__pycache__" not in f.parts]


_STAGE = re.compile(r"^  (\w+):\s*(#.*)?$")
_CODE_DEP = re.compile(rf"^(\s+)- src/{NAME}/\S*\s*$")


def regenerate(dvc_yaml: str) -> str:
    """``dvc_yaml``'s text with each stage's run of code deps (``- src/motionrnn/...`` lines)
    replaced by code_deps of the modules its cmd runs; everything else is kept as it is."""
    import yaml

    stages = yaml.safe_load(dvc_yaml)["stages"]
    out, stage = [], None
    lines = dvc_yaml.splitlines(keepends=True)
    i = 0
    while i < len(lines):
        line = lines[i]
        match = _STAGE.match(line)
        if match:
            stage = match[1]
        dep = _CODE_DEP.match(line)
        if dep and stage is not None:
            while i < len(lines) and _CODE_DEP.match(lines[i]):
                i += 1
            spec = stages[stage].get("do", stages[stage])
            out += [f"{dep[1]}- {d}\n" for d in code_deps(stage_modules(spec["cmd"]))]
            continue
        out.append(line)
        i += 1
    return "".join(out)


def main() -> None:
    """`make deps`: rewrite dvc.yaml's code deps from the import closures."""
    import argparse

    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("dvc_yaml", nargs="?", type=Path, default=Path("dvc.yaml"))
    args = parser.parse_args()
    text = args.dvc_yaml.read_text(encoding="utf-8")
    new = regenerate(text)
    if new != text:
        args.dvc_yaml.write_text(new, encoding="utf-8")
    print(f"{args.dvc_yaml}: code deps {'rewritten' if new != text else 'already current'}")


if __name__ == "__main__":
    main()
