"""The package's layers: every import points down (or within a layer), and the library below the
pipeline knows nothing of Hydra, DVC or MLflow."""

import ast

import pytest

from motionrnn.pipeline.codedeps import PACKAGE

# Lowest first. A module may import modules of its own layer and of the layers below it.
LAYERS = [
    ("errors", "sections", "kernels"),
    ("geometry",),
    ("motion",),
    ("io", "baselines", "sync", "faults", "markdown", "units", "checkpoints"),
    ("data", "models"),
    ("evaluation", "render"),
    ("inference", "scoring"),
    ("live",),
    ("learned",),
    ("refining",),
    ("cli",),
    ("pipeline",),
]
RANK = {name: rank for rank, names in enumerate(LAYERS) for name in names}
APPLICATION_ONLY = ("hydra", "omegaconf", "dvc", "mlflow")


def modules() -> dict[str, set[str]]:
    """Every module of the package (its first name under motionrnn) -> the modules it imports,
    third-party ones by their top-level name, the package's own as 'motionrnn.<first name>'."""
    out = {}
    for file in sorted(PACKAGE.rglob("*.py")):
        relative = file.relative_to(PACKAGE)
        if relative.as_posix() == "__init__.py":
            continue
        imported = set()
        for node in ast.walk(ast.parse(file.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                imported.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                imported.add(node.module)
        out[relative.as_posix()] = {".".join(name.split(".")[:2]) if name.startswith("motionrnn.") else name.split(".")[0]
                                    for name in imported}
    return out


MODULES = modules()


def layer_of(path: str) -> str:
    return path.split("/")[0].removesuffix(".py")


def test_every_module_has_a_layer():
    assert not sorted({layer_of(p) for p in MODULES} - set(RANK)), "add the new module to LAYERS"


@pytest.mark.parametrize("path", sorted(MODULES))
def test_imports_point_down(path):
    own = RANK[layer_of(path)]
    upward = sorted(name for name in MODULES[path] if name.startswith("motionrnn.")
                    and RANK[name.split(".")[1]] > own)
    assert not upward, f"{path} (layer {layer_of(path)}) imports upward: {upward}"
    if layer_of(path) != "pipeline":
        assert not sorted(MODULES[path] & set(APPLICATION_ONLY)), f"{path} imports the application's tools"


def test_the_check_finds_an_upward_import(monkeypatch):
    MODULES["motion.py"].add("motionrnn.pipeline")
    try:
        with pytest.raises(AssertionError, match="imports upward"):
            test_imports_point_down("motion.py")
    finally:
        MODULES["motion.py"].discard("motionrnn.pipeline")
