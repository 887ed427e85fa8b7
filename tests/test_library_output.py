"""The library never prints: outside ``ivos_bench/cli/`` no module calls ``print``,
``click.echo``/``click.secho`` or writes to ``sys.stdout``/``sys.stderr`` (warnings and
progress lines go to the ``ivos_bench`` loggers; tqdm bars are the one thing on stderr)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "ivos_bench"


def _prints(tree: ast.AST) -> list[tuple[int, str]]:
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and node.id == "print":
            found.append((node.lineno, "print"))
        elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
            owner, attr = node.value.id, node.attr
            if owner == "click" and attr in ("echo", "secho"):
                found.append((node.lineno, f"click.{attr}"))
        if (isinstance(node, ast.Attribute) and node.attr == "write"
                and isinstance(node.value, ast.Attribute)
                and isinstance(node.value.value, ast.Name) and node.value.value.id == "sys"
                and node.value.attr in ("stdout", "stderr")):
            found.append((node.lineno, f"sys.{node.value.attr}.write"))
    return found


def test_the_checker_finds_each_form() -> None:
    src = "print(1)\nlog = print\nclick.echo('x')\nsys.stderr.write('x')\nsys.stdout.write('x')\n"
    assert [what for _, what in sorted(_prints(ast.parse(src)))] == [
        "print", "print", "click.echo", "sys.stderr.write", "sys.stdout.write"]


def test_no_library_module_prints() -> None:
    found = [f"{path.relative_to(ROOT.parent)}:{line}: {what}"
             for path in sorted(ROOT.rglob("*.py")) if "cli" not in path.relative_to(ROOT).parts
             for line, what in _prints(ast.parse(path.read_text(encoding="utf-8")))]
    assert found == []
