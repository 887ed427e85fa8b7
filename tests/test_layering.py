"""The data flows one way (docs/ARCHITECTURE.md): no module imports a higher layer, and
the bundled segmenters use only the public interface and the leaf helpers."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Top-level module or subpackage of ivos_bench -> layer (higher sits on top).
LAYER = {
    "errors": 0, "atomic": 0, "segmenter": 0, "resources": 0, "jsonfile": 0, "vocab": 0,
    "png": 0, "progress": 0,
    "annotations": 1, "masks": 1, "trajectory": 1, "metrics": 1, "run_folder": 1,
    "layouts": 2, "index": 2,
    "evaluate": 3,
    "harness": 4,
    "submission": 5, "leaderboard": 5, "viz": 5, "synth": 5,
    "demo": 6,
    "cli": 7,
}
#: Same-layer imports that are part of the design.
SAME_LAYER_OK = {("atomic", "errors"), ("resources", "errors"), ("jsonfile", "errors"),
                 ("segmenter", "vocab"),
                 ("annotations", "masks"), ("index", "layouts"), ("submission", "leaderboard")}
#: What baselines/ may import from ivos_bench: the plugin interface and the leaf helpers.
BASELINE_OK = {"segmenter", "errors", "atomic"}


def _imports(path: Path) -> list[str]:
    mods: list[str] = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            mods.append(node.module)
        elif isinstance(node, ast.Import):
            mods.extend(a.name for a in node.names)
    return mods


def _target(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if parts[0] == "ivos_bench" and len(parts) > 1 else None


def test_every_package_module_has_a_layer() -> None:
    tops = {p.relative_to(ROOT / "ivos_bench").parts[0].removesuffix(".py")
            for p in (ROOT / "ivos_bench").rglob("*.py")}
    assert tops - {"__init__", "__main__"} <= set(LAYER)


def test_no_module_imports_a_higher_layer() -> None:
    bad = []
    for path in sorted((ROOT / "ivos_bench").rglob("*.py")):
        me = path.relative_to(ROOT / "ivos_bench").parts[0].removesuffix(".py")
        if me not in LAYER:
            continue
        for module in _imports(path):
            # only the CLI's MotAdapt-specific `train` verb may reach into a plugin
            if module.split(".")[0] == "baselines" and me != "cli":
                bad.append(f"{path.relative_to(ROOT)} imports the plugin {module}")
            other = _target(module)
            if other is None or other == me or other not in LAYER:
                continue
            if LAYER[other] > LAYER[me] or (LAYER[other] == LAYER[me]
                                              and (me, other) not in SAME_LAYER_OK):
                bad.append(f"{path.relative_to(ROOT)} imports {module}")
    assert bad == []


def test_baselines_use_only_the_public_interface() -> None:
    bad = []
    for path in sorted((ROOT / "baselines").rglob("*.py")):
        for module in _imports(path):
            other = _target(module)
            if other is not None and other not in BASELINE_OK:
                bad.append(f"{path.relative_to(ROOT)} imports {module}")
    assert bad == []
