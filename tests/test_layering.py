"""The data flows one way (docs/ARCHITECTURE.md): no module imports a higher layer, the
library imports no plugin, plugins use only the public interface, and no module uses a
private name (``_x``) of another module.

Every import form is resolved to the module (the file) it loads: ``import a.b``,
``from a import b`` (``b`` a submodule or a name), ``from ivos_bench import x``, relative
imports, and imports inside functions. The first tests check the resolver itself on
synthetic sources; the last ones check the tree.
"""

from __future__ import annotations

import ast
from collections.abc import Collection, Iterable
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("ivos_bench", "baselines")

#: Module or package of ivos_bench (dotted, relative to ``ivos_bench``; ``__init__`` is the
#: top-level package module itself) -> layer (higher sits on top). A module takes the layer
#: of its longest listed prefix, so a module can sit below its package (a leaf inside it).
LAYER = {
    "errors": 0, "atomic": 0, "segmenter": 0, "resources": 0, "jsonfile": 0, "version": 0,
    "vocab": 0, "png": 0, "progress": 0, "naming": 0, "parallel": 0, "jpeg_header": 0,
    "storage": 0,
    "annotations": 1, "masks": 1, "trajectory": 1, "metrics": 1, "run_folder": 1,
    "layouts": 2, "index": 2, "__init__": 2,
    "evaluate": 3,
    "harness": 4,
    "submission": 5, "leaderboard": 5, "viz": 5, "synth": 5,
    "demo": 6, "live": 6,
    "cli": 7, "__main__": 7,
}
#: Imports between different entries of one layer that are part of the design.
SAME_LAYER_OK = {("atomic", "errors"), ("storage", "errors"), ("storage", "atomic"),
                 ("jsonfile", "storage"), ("resources", "errors"), ("resources", "atomic"),
                 ("jsonfile", "errors"),
                 ("segmenter", "vocab"),
                 ("annotations", "masks"), ("index", "layouts"), ("submission", "leaderboard"),
                 ("__init__", "index"), ("__main__", "cli")}
#: What baselines/ may import from ivos_bench: the plugin interface, the leaf helpers
#: (errors, atomic writes, progress bars) and the top-level package (``open_index``,
#: ``IvosError``, ``__version__``).
BASELINE_OK = {"segmenter", "errors", "atomic", "progress", "__init__"}


# ---------------------------------------------------------------------------- resolver


@dataclass(frozen=True)
class Import:
    """One import (or private attribute use) in module ``source``, line ``line``:
    ``target`` is the module it loads (its file), ``name`` the attribute taken from it
    (None when the module itself is bound; ``*`` for a star import)."""

    source: str
    target: str
    name: str | None
    line: int

    def __str__(self) -> str:
        return self.target + (f".{self.name}" if self.name else "")


def module_files(root: Path, packages: Iterable[str] = PACKAGES) -> dict[str, Path]:
    """Dotted module name -> its file, for every ``.py`` under the packages in ``root``."""
    files: dict[str, Path] = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            files[".".join(parts)] = path
    return files


def _resolve_base(source: str, is_package: bool, level: int, module: str | None) -> str:
    """The absolute module a ``from`` import of ``level`` dots names, from ``source``."""
    if level == 0:
        return module or ""
    parts = source.split(".") if is_package else source.split(".")[:-1]
    if level - 1 > len(parts) - 1:
        raise ValueError(f"relative import beyond the top-level package in {source}")
    parts = parts[:len(parts) - (level - 1)]
    return ".".join([*parts, module] if module else parts)


def _longest_prefix(dotted: str, keys: Collection[str]) -> str | None:
    """The longest dotted prefix of ``dotted`` (itself included) among ``keys``, or None."""
    parts = dotted.split(".")
    for n in range(len(parts), 0, -1):
        prefix = ".".join(parts[:n])
        if prefix in keys:
            return prefix
    return None


def _dotted(node: ast.expr) -> str | None:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        base = _dotted(node.value)
        return f"{base}.{node.attr}" if base else None
    return None


def resolve_imports(source: str, text: str, modules: Collection[str], *,
                    is_package: bool = False) -> list[Import]:
    """Every import of ``text`` (the code of module ``source``; ``is_package`` for an
    ``__init__.py``) that reaches a module of ``modules``, resolved to that module, plus
    every ``module._private`` attribute read through a name bound to such a module.
    Imports anywhere count (inside functions, ``if TYPE_CHECKING:``). An ``ivos_bench`` or
    ``baselines`` name that is no known module is reported with ``target`` as written."""
    found: list[Import] = []
    bound: dict[str, str] = {}  # local name -> the module it is bound to
    tree = ast.parse(text, filename=source)

    def add(target: str, name: str | None, line: int) -> None:
        if target in modules or target.split(".")[0] in PACKAGES:
            found.append(Import(source, target, name, line))

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(alias.name, None, node.lineno)
                if alias.asname:
                    bound[alias.asname] = alias.name
                else:
                    top = alias.name.split(".")[0]
                    bound[top] = top
        elif isinstance(node, ast.ImportFrom):
            base = _resolve_base(source, is_package, node.level, node.module)
            for alias in node.names:
                sub = f"{base}.{alias.name}" if base else alias.name
                if alias.name != "*" and sub in modules:
                    add(sub, None, node.lineno)
                    bound[alias.asname or alias.name] = sub
                else:
                    add(base, alias.name, node.lineno)
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and node.attr.startswith("_"):
            chain = _dotted(node.value)
            if chain is None or chain.split(".")[0] not in bound:
                continue
            head, _, rest = chain.partition(".")
            full = bound[head] + (f".{rest}" if rest else "")
            if full in modules:
                found.append(Import(source, full, node.attr, node.lineno))
    return found


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def entry(module: str) -> str | None:
    """The :data:`LAYER` key that places ``module`` of ivos_bench (None: not listed)."""
    if module == "ivos_bench":
        return "__init__"
    return _longest_prefix(module.removeprefix("ivos_bench."), LAYER)


def violations(imp: Import, modules: Collection[str]) -> list[str]:
    """What is wrong with ``imp`` under the rules of this file (empty: nothing)."""
    bad = []
    where = f"{imp.source} imports {imp}"
    if imp.target not in modules:
        bad.append(f"{where} (no such module)")
    # a private name of another module, or a private module from outside its package
    if imp.name and imp.name != "*" and _private(imp.name) and imp.target != imp.source:
        bad.append(f"{where} (private name of another module)")
    parts = imp.target.split(".")
    for i, part in enumerate(parts):
        package = ".".join(parts[:i])
        if _private(part) and not (imp.source + ".").startswith(package + "."):
            bad.append(f"{where} (private module of {package})")
    mine, theirs = imp.source.split(".")[0], parts[0]
    if mine == "ivos_bench" and theirs == "baselines":
        bad.append(f"{where} (the library imports a plugin)")
    elif mine == "ivos_bench" and theirs == "ivos_bench":
        me, other = entry(imp.source), entry(imp.target)
        if me is None or other is None or me == other:
            return bad
        if LAYER[other] > LAYER[me]:
            bad.append(f"{where} (higher layer: {other} {LAYER[other]} > {me} {LAYER[me]})")
        elif LAYER[other] == LAYER[me] and (me, other) not in SAME_LAYER_OK:
            bad.append(f"{where} (same layer {LAYER[me]}: {me} -> {other} not in SAME_LAYER_OK)")
    elif mine == "baselines" and theirs == "ivos_bench" and entry(imp.target) not in BASELINE_OK:
        bad.append(f"{where} (plugins use only {', '.join(sorted(BASELINE_OK))})")
    return bad


def check_tree(root: Path) -> dict[str, list[int]]:
    """Every violation under ``root``'s packages -> the lines (of its module) showing it."""
    files = module_files(root)
    found: dict[str, list[int]] = {}
    for module, path in files.items():
        text = path.read_text()
        for imp in resolve_imports(module, text, files, is_package=path.name == "__init__.py"):
            for v in violations(imp, files):
                found.setdefault(v, []).append(imp.line)
    return found


# ------------------------------------------------------------- the resolver, on its own

MODULES = {"ivos_bench", "ivos_bench.index", "ivos_bench.index.api", "ivos_bench.index.schema",
           "ivos_bench.harness", "ivos_bench.harness.units", "ivos_bench.errors",
           "ivos_bench.metrics", "ivos_bench.metrics._arrays", "ivos_bench.metrics.region",
           "ivos_bench.cli", "ivos_bench.cli.train", "baselines", "baselines.motadapt",
           "baselines.motadapt.train", "ivos_bench.evaluate", "ivos_bench.evaluate.run",
           "ivos_bench.masks"}


def targets(source: str, text: str, *, is_package: bool = False) -> list[str]:
    return [str(i) for i in resolve_imports(source, text, MODULES, is_package=is_package)]


@pytest.mark.parametrize(("text", "expected"), [
    ("import ivos_bench.harness.units", ["ivos_bench.harness.units"]),
    ("import ivos_bench.harness.units as u", ["ivos_bench.harness.units"]),
    ("from ivos_bench.harness import units", ["ivos_bench.harness.units"]),
    ("from ivos_bench.harness.units import plan_units", ["ivos_bench.harness.units.plan_units"]),
    ("from ivos_bench import harness, open_index", ["ivos_bench.harness", "ivos_bench.open_index"]),
    ("from ivos_bench import *", ["ivos_bench.*"]),
    ("import numpy, os.path\nfrom pandas import DataFrame", []),
    ("def f():\n    if True:\n        from ivos_bench.harness import units\n",
     ["ivos_bench.harness.units"]),
    ("class C:\n    def m(self):\n        import baselines.motadapt.train\n",
     ["baselines.motadapt.train"]),
    ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from ivos_bench.index import api\n",
     ["ivos_bench.index.api"]),
    ("import ivos_bench.nowhere", ["ivos_bench.nowhere"]),
])
def test_absolute_and_lazy_forms_resolve_to_modules(text: str, expected: list[str]) -> None:
    assert targets("ivos_bench.evaluate.run", text) == expected


@pytest.mark.parametrize(("source", "is_package", "text", "expected"), [
    ("ivos_bench.evaluate.run", False, "from . import run", ["ivos_bench.evaluate.run"]),
    ("ivos_bench.evaluate.run", False, "from .. import harness", ["ivos_bench.harness"]),
    ("ivos_bench.evaluate.run", False, "from ..harness.units import plan",
     ["ivos_bench.harness.units.plan"]),
    ("ivos_bench.evaluate.run", False, "from ..index import api, Index",
     ["ivos_bench.index.api", "ivos_bench.index.Index"]),
    ("ivos_bench.evaluate.run", False, "from .. import open_index", ["ivos_bench.open_index"]),
    ("ivos_bench.evaluate", True, "from .run import x", ["ivos_bench.evaluate.run.x"]),
    ("ivos_bench.evaluate", True, "from ..harness import units", ["ivos_bench.harness.units"]),
    ("ivos_bench", True, "from .index.api import open_index", ["ivos_bench.index.api.open_index"]),
    ("ivos_bench.cli.train", False, "def f():\n    from ...baselines import motadapt\n", None),
])
def test_relative_forms_resolve_from_the_importing_module(
        source: str, is_package: bool, text: str, expected: list[str] | None) -> None:
    if expected is None:
        with pytest.raises(ValueError, match="beyond the top-level package"):
            targets(source, text, is_package=is_package)
    else:
        assert targets(source, text, is_package=is_package) == expected


def test_private_attributes_are_seen_through_bound_modules() -> None:
    text = ("import ivos_bench.harness.units\nimport ivos_bench.index.api as api\n"
            "from ivos_bench.metrics import region\nimport numpy as np\n"
            "a = ivos_bench.harness.units._INDEXES\nb = api._cache\nc = region._edge(1)\n"
            "d = np._core\ne = api.__name__\nf = self._private\n")
    found = resolve_imports("ivos_bench.evaluate.run", text, MODULES)
    assert sorted((str(i), i.line) for i in found if i.name) == [
        ("ivos_bench.harness.units._INDEXES", 5), ("ivos_bench.index.api.__name__", 9),
        ("ivos_bench.index.api._cache", 6), ("ivos_bench.metrics.region._edge", 7)]


HARNESS_UP = "(higher layer: harness 4 > evaluate 3)"


@pytest.mark.parametrize(("source", "text", "expected"), [
    # a higher layer, however it is imported
    ("ivos_bench.evaluate.run", "from ..harness import units",
     [f"ivos_bench.evaluate.run imports ivos_bench.harness.units {HARNESS_UP}"]),
    ("ivos_bench.evaluate.run", "from ivos_bench import harness",
     [f"ivos_bench.evaluate.run imports ivos_bench.harness {HARNESS_UP}"]),
    ("ivos_bench.evaluate.run", "def f():\n    from .. import harness\n",
     [f"ivos_bench.evaluate.run imports ivos_bench.harness {HARNESS_UP}"]),
    ("ivos_bench.evaluate.run", "import ivos_bench.harness.units as u",
     [f"ivos_bench.evaluate.run imports ivos_bench.harness.units {HARNESS_UP}"]),
    # within an entry, and downwards: fine
    ("ivos_bench.index.api", "from . import schema\nfrom .. import errors", []),
    ("ivos_bench.index.api", "from ivos_bench.metrics import region", []),
    ("ivos_bench.harness.units", "from ivos_bench.evaluate.run import score", []),
    # the same layer needs SAME_LAYER_OK
    ("ivos_bench.metrics.region", "import ivos_bench.masks",
     ["ivos_bench.metrics.region imports ivos_bench.masks "
      "(same layer 1: metrics -> masks not in SAME_LAYER_OK)"]),
    # the library never imports a plugin, the CLI included
    ("ivos_bench.cli.train", "def f():\n    import baselines.motadapt.train\n",
     ["ivos_bench.cli.train imports baselines.motadapt.train (the library imports a plugin)"]),
    # private names of another module, private modules outside their package
    ("ivos_bench.evaluate.run", "from ivos_bench.harness.units import _INDEXES",
     ["ivos_bench.evaluate.run imports ivos_bench.harness.units._INDEXES "
      "(private name of another module)",
      f"ivos_bench.evaluate.run imports ivos_bench.harness.units._INDEXES {HARNESS_UP}"]),
    ("baselines.motadapt.cli", "from .train import _seed",
     ["baselines.motadapt.cli imports baselines.motadapt.train._seed "
      "(private name of another module)"]),
    ("ivos_bench.metrics.region", "from ._arrays import as_masks", []),
    ("ivos_bench.index.api", "from ivos_bench.metrics._arrays import as_masks",
     ["ivos_bench.index.api imports ivos_bench.metrics._arrays.as_masks "
      "(private module of ivos_bench.metrics)"]),
    ("ivos_bench.index.api", "from ivos_bench import __version__",
     ["ivos_bench.index.api imports ivos_bench.__version__ "
      "(same layer 2: index -> __init__ not in SAME_LAYER_OK)"]),
    # plugins: the interface, the leaf helpers and the top-level package only
    ("baselines.motadapt.train", "from ivos_bench.index.api import open_index",
     ["baselines.motadapt.train imports ivos_bench.index.api.open_index "
      "(plugins use only __init__, atomic, errors, progress, segmenter)"]),
    ("baselines.motadapt.train", "from ivos_bench import open_index, errors", []),
    ("ivos_bench.index.api", "import ivos_bench.nowhere",
     ["ivos_bench.index.api imports ivos_bench.nowhere (no such module)"]),
])
def test_rules_flag_each_kind_of_violation(source: str, text: str, expected: list[str]) -> None:
    found = resolve_imports(source, text, MODULES)
    assert [v for i in found for v in violations(i, MODULES)] == expected


def test_entries_can_be_modules_inside_packages(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(LAYER, "index.vocabulary", 0)
    modules = {*MODULES, "ivos_bench.index.vocabulary"}
    leaf = resolve_imports("ivos_bench.index.vocabulary", "from . import schema", modules)
    assert [v for i in leaf for v in violations(i, modules)] == [
        "ivos_bench.index.vocabulary imports ivos_bench.index.schema "
        "(higher layer: index 2 > index.vocabulary 0)"]
    user = resolve_imports("ivos_bench.metrics.region", "from ..index import vocabulary", modules)
    assert [v for i in user for v in violations(i, modules)] == []


def test_module_files_resolves_packages_and_modules(tmp_path: Path) -> None:
    for rel in ("ivos_bench/__init__.py", "ivos_bench/a.py", "ivos_bench/p/__init__.py",
                "ivos_bench/p/b.py", "baselines/__init__.py"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("")
    assert module_files(tmp_path) == {
        "ivos_bench": tmp_path / "ivos_bench/__init__.py",
        "ivos_bench.a": tmp_path / "ivos_bench/a.py",
        "ivos_bench.p": tmp_path / "ivos_bench/p/__init__.py",
        "ivos_bench.p.b": tmp_path / "ivos_bench/p/b.py",
        "baselines": tmp_path / "baselines/__init__.py"}


# ------------------------------------------------------------------------- the tree


def test_every_module_has_a_layer_and_every_entry_a_module() -> None:
    modules = module_files(ROOT, ["ivos_bench"])
    assert [m for m in modules if entry(m) is None] == []
    named = {"__init__": "ivos_bench", **{k: f"ivos_bench.{k}" for k in LAYER if k != "__init__"}}
    assert [k for k, m in named.items() if m not in modules] == []
    assert {k for pair in SAME_LAYER_OK for k in pair} | BASELINE_OK <= set(LAYER)


def test_the_tree_keeps_the_layering() -> None:
    found = check_tree(ROOT)
    assert found == {}, "\n".join(f"{v} (line {', '.join(map(str, n))})"
                                   for v, n in found.items())
