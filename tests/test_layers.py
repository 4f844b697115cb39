"""The layers of `orchestrator/` import only downwards (the order in orchestrator/__init__.py), and
the shared leaves import no layer. Imports inside functions count too."""

from __future__ import annotations

import ast
from pathlib import Path

import orchestrator

PACKAGE = Path(orchestrator.__file__).parent
LAYERS = ["config", "fmu", "system", "ssp", "master", "metrics", "optimize", "study", "cli"]
LEAVES = {"errors", "paths", "folders", "provenance", "stop_signals"}


def _room(module: str) -> str | None:
    """'orchestrator.fmu.archive' -> 'fmu'; None for the package itself and its __main__."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[0] == "orchestrator" and parts[1] != "__main__" else None


def _imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
        elif isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
    return {name for name in names if name.startswith("orchestrator.")}


def test_the_layers_import_only_downwards():
    assert set(LAYERS) | LEAVES | {"__init__", "__main__"} >= {p.stem if p.is_file() else p.name for p in
                                                                PACKAGE.iterdir() if p.suffix == ".py" or
                                                                (p.is_dir() and (p / "__init__.py").exists())}
    upward = []
    for path in sorted(PACKAGE.rglob("*.py")):
        here = _room("orchestrator." + ".".join(path.relative_to(PACKAGE).with_suffix("").parts))
        for module in _imports(path):
            there = _room(module)
            if here is None or there is None or there == here:
                continue
            if here in LEAVES:
                ok = there in LEAVES
            else:
                ok = there in LEAVES or LAYERS.index(there) < LAYERS.index(here)
            if not ok:
                upward.append(f"{path.relative_to(PACKAGE)} imports {module}")
    assert not upward, upward
