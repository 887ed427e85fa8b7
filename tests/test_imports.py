"""The package imports in any order: ``from ivos_bench import <subpackage>`` gives the
subpackage in a fresh interpreter, no name of the package shadows a submodule, and
``import ivos_bench`` stays light."""

from __future__ import annotations

import importlib
import os
import pkgutil
import subprocess
import sys
import types
from pathlib import Path

import pytest

import ivos_bench

ROOT = Path(__file__).resolve().parents[1]
PUBLIC = [m for m in pkgutil.iter_modules(ivos_bench.__path__)
          if not m.name.startswith("_")]
SUBPACKAGES = sorted(m.name for m in PUBLIC if m.ispkg)
MODULES = sorted(m.name for m in PUBLIC if not m.ispkg)
HEAVY = ("numpy", "pandas", "pyarrow", "scipy", "cv2", "PIL", "torch", "rerun", "click")


def _fresh(code: str) -> str:
    """Run ``code`` in a new interpreter with this checkout first on the path; its stdout."""
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_the_public_subpackages_are_found() -> None:
    assert {"annotations", "index", "harness", "evaluate", "metrics", "layouts",
            "leaderboard", "viz", "synth", "trajectory", "cli"} <= set(SUBPACKAGES)


@pytest.mark.parametrize("name", SUBPACKAGES)
def test_from_ivos_bench_import_a_subpackage_first_thing(name: str) -> None:
    out = _fresh(f"from ivos_bench import {name} as m\n"
                 "import sys, types\n"
                 f"assert isinstance(m, types.ModuleType), repr(m)\n"
                 f"print(m is sys.modules['ivos_bench.{name}'], m.__name__)")
    assert out == f"True ivos_bench.{name}"


def test_from_ivos_bench_import_every_module_first_thing() -> None:
    out = _fresh(f"from ivos_bench import {', '.join(MODULES)}\n"
                 "import sys\n"
                 f"print(all(sys.modules['ivos_bench.' + n] is globals()[n] for n in "
                 f"{MODULES!r}))")
    assert out == "True"


def test_no_name_of_the_package_shadows_a_submodule() -> None:
    """A name bound in ``ivos_bench/__init__.py`` (``from __future__ import annotations``
    binds ``annotations``) hides the submodule of that name from ``from ivos_bench
    import``."""
    for m in PUBLIC:
        bound = vars(ivos_bench).get(m.name)
        if bound is not None:
            assert bound is importlib.import_module(f"ivos_bench.{m.name}"), m.name
            assert isinstance(bound, types.ModuleType)


def test_import_ivos_bench_is_light() -> None:
    out = _fresh("import sys, ivos_bench\n"
                 "ivos_bench.open_index, ivos_bench.IvosError, ivos_bench.__version__\n"
                 f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))")
    assert out == "[]"
