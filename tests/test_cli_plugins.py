"""Plugin CLI verbs (the ``ivos_bench.commands`` entry-point group), with throwaway
distributions written to tmp_path and put on sys.path: listed by --help without being
imported, run, and the clash / double registration / broken import cases."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from importlib import metadata
from pathlib import Path

import pytest
from cli_main import run_main

from ivos_bench import cli
from ivos_bench.cli.plugins import COMMAND_GROUP, plugin_verbs
from ivos_bench.errors import IvosError

ROOT = Path(__file__).resolve().parents[1]

HELLO = '''
import click

@click.command()
@click.option("--name", default="world")
def hello(name):
    """Say hello."""
    click.echo(f"hello {name}")

not_a_command = 42
'''


@pytest.fixture()
def site(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """A folder on sys.path for fake distributions; their modules are forgotten after."""
    monkeypatch.syspath_prepend(str(tmp_path))
    yield tmp_path
    for name in [m for m in sys.modules if m.startswith("fakeplug")]:
        del sys.modules[name]


def distribution(site: Path, name: str, verbs: dict[str, str],
                 modules: dict[str, str] | None = None) -> None:
    """Write distribution ``name`` registering ``verbs`` (verb -> ``module:attr``) and the
    top-level ``modules`` (name -> source) into ``site``."""
    info = site / f"{name.replace('-', '_')}-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 1.0\n")
    lines = "".join(f"{verb} = {target}\n" for verb, target in verbs.items())
    (info / "entry_points.txt").write_text(f"[{COMMAND_GROUP}]\n{lines}")
    for module, text in (modules or {}).items():
        (site / f"{module}.py").write_text(text)


def plugin_rows(help_text: str) -> list[str]:
    return help_text.split("Plugin commands", 1)[1].splitlines()[1:]


def test_plugin_verb_is_listed_without_import_and_runs(
        site: Path, capsys: pytest.CaptureFixture[str]) -> None:
    distribution(site, "fakeplug", {"hello": "fakeplug_verbs:hello"}, {"fakeplug_verbs": HELLO})
    code, out, err = run_main(["--help"], capsys)
    assert code == 0 and err == ""
    assert any(row.split() == ["hello", "fakeplug_verbs:hello", "(from", "fakeplug)"]
               for row in plugin_rows(out))
    assert "fakeplug_verbs" not in sys.modules
    code, out, _ = run_main(["hello", "--help"], capsys)
    assert code == 0 and "Say hello." in out and "--name" in out
    code, out, err = run_main(["hello", "--name", "robot"], capsys)
    assert (code, out, err) == (0, "hello robot\n", "")


def test_a_plugin_verb_named_like_a_core_verb_is_ignored_with_a_warning(
        site: Path, capsys: pytest.CaptureFixture[str]) -> None:
    distribution(site, "fakeplug", {"run": "fakeplug_verbs:hello", "hello": "fakeplug_verbs:hello"},
                 {"fakeplug_verbs": HELLO})
    code, out, err = run_main(["--help"], capsys)
    assert code == 0
    assert err == ("warning: plugin verb 'run' of fakeplug_verbs:hello (from fakeplug) is "
                   "ignored: 'run' is a core verb\n")
    listed = [row.split()[0] for row in plugin_rows(out) if row.strip()]
    assert "hello" in listed and "run" not in listed
    code, out, _ = run_main(["run", "--help"], capsys)
    assert code == 0 and "--segmenter" in out and "Say hello" not in out


def test_a_verb_two_plugins_register_is_refused_by_name(
        site: Path, capsys: pytest.CaptureFixture[str]) -> None:
    distribution(site, "fakeplug-a", {"hello": "fakeplug_verbs:hello"}, {"fakeplug_verbs": HELLO})
    distribution(site, "fakeplug-b", {"hello": "fakeplug_other:hello"})
    code, out, err = run_main(["--help"], capsys)
    assert code == 0 and "hello" not in "".join(plugin_rows(out))
    assert "plugin verb 'hello' is ignored: it is registered by" in err
    assert "(from fakeplug-a)" in err and "(from fakeplug-b)" in err
    code, _, err = run_main(["hello"], capsys)
    assert code == 1 and err.startswith("error: plugin verb 'hello' is ignored")
    assert "Traceback" not in err


@pytest.mark.parametrize(("target", "source", "message"), [
    ("fakeplug_missing:hello", None,
     "error: cannot load the plugin verb 'broken' of fakeplug_missing:hello (from fakeplug): "
     "ModuleNotFoundError: No module named 'fakeplug_missing' (run with --debug for the "
     "traceback)"),
    ("fakeplug_bad:hello", "import click\nraise RuntimeError('no GPU here')\n",
     "error: cannot load the plugin verb 'broken' of fakeplug_bad:hello (from fakeplug): "
     "RuntimeError: no GPU here (run with --debug for the traceback)"),
    ("fakeplug_verbs:nowhere", HELLO,
     "error: cannot load the plugin verb 'broken' of fakeplug_verbs:nowhere (from fakeplug): "
     "AttributeError: module 'fakeplug_verbs' has no attribute 'nowhere' (run with --debug "
     "for the traceback)"),
    ("fakeplug_verbs:not_a_command", HELLO,
     "error: the plugin verb 'broken' of fakeplug_verbs:not_a_command (from fakeplug) is not "
     "a click command (got int)"),
])
def test_a_broken_plugin_verb_is_one_error_line_and_debug_shows_the_traceback(
        site: Path, capsys: pytest.CaptureFixture[str], target: str, source: str | None,
        message: str) -> None:
    module = target.split(":")[0]
    distribution(site, "fakeplug", {"broken": target}, {module: source} if source else None)
    code, out, err = run_main(["--help"], capsys)
    assert code == 0 and "broken" in out  # listing imports nothing, so it cannot know
    code, _, err = run_main(["broken", "--help"], capsys)
    assert code == 1 and err == message + "\n"
    with pytest.raises(IvosError) as exc:
        cli.main(["--debug", "broken"])
    assert exc.value.__cause__ is not None or "not a click command" in message


def test_the_bundled_train_verb_is_the_installed_plugin_verb() -> None:
    tomllib = pytest.importorskip("tomllib")
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())[
        "project"]["entry-points"][COMMAND_GROUP]
    assert declared == {"train": "baselines.motadapt.cli:train"}
    installed = {name: ep.value for name, ep in plugin_verbs(cli.VERBS).verbs.items()}
    assert installed.items() >= declared.items(), (
        "the installed metadata is stale: run `pip install -e .` again")
    assert {ep.name for ep in metadata.entry_points(group=COMMAND_GROUP)} & set(cli.VERBS) == set()


def test_help_and_train_help_import_no_plugin_and_no_torch() -> None:
    probe = (
        "import sys\n"
        "from ivos_bench.cli import main\n"
        "try:\n    main(sys.argv[1:])\nexcept SystemExit:\n    pass\n"
        "print('LOADED=' + ','.join(m for m in ('baselines', 'torch') if m in sys.modules))\n"
    )
    for argv, loaded in ((["--help"], ""), (["train", "--help"], "baselines")):
        result = subprocess.run([sys.executable, "-c", probe, *argv], capture_output=True,
                                text=True, check=True)
        assert result.stdout.strip().splitlines()[-1] == f"LOADED={loaded}", argv
