"""The wheel, installed, used from a folder outside the checkout (issue #21).

One module-scoped virtual environment: the wheel is built from a copy of the sources and
installed into a fresh venv with its dependencies (the CPU torch of constraints.txt, from
local files only: a CUDA build is never downloaded; pip's wheel cache is reused). The
same venv then serves a ``pip install --user`` of the wheel into a temporary
``PYTHONUSERBASE``. Each install runs the verbs a user would: ``--version``, ``info
--paths``, ``demo --preset tiny``, ``segmenters``, ``leaderboard show|add``, ``index``,
``run``, ``evaluate`` and ``view --save``, with the user's folders in a temporary home.

It skips, saying why, when the environment cannot be built here (no venv/ensurepip, no
setuptools to build with and no network, no local CPU torch wheel, dependencies that
cannot be found); a failure of the installed package itself fails. About 5 minutes on
2 cores, most of it installing the dependencies.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

import ivos_bench

pytestmark = pytest.mark.slow

ROOT = Path(ivos_bench.__file__).resolve().parents[1]
CONSTRAINTS = ROOT / "constraints.txt"
#: What the wheel is built from: the project's own files (no build outputs, no caches).
SOURCES = ("pyproject.toml", "README.md", "LICENSE", "ivos_bench", "baselines")
#: pip output that means "cannot get it here", not "the package is broken".
UNAVAILABLE = re.compile(r"No matching distribution|Could not find a version|NewConnectionError|"
                         r"Network is unreachable|Temporary failure in name resolution|"
                         r"ProxyError|ReadTimeout|ConnectTimeout|HTTPError|SSLError",
                         re.IGNORECASE)


def _run(cmd: list[str], *, cwd: Path, env: dict[str, str] | None = None,
         timeout: float = 900) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout, check=False)


def _tail(proc: subprocess.CompletedProcess[str], lines: int = 8) -> str:
    return "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-lines:])


def _pip(python: Path, args: list[str], *, cwd: Path, what: str,
         env: dict[str, str] | None = None) -> None:
    """``python -m pip ARGS``; skip when what it needs cannot be found here, else fail."""
    proc = _run([str(python), "-m", "pip", "--disable-pip-version-check", *args], cwd=cwd,
                env=env)
    if proc.returncode != 0:
        if UNAVAILABLE.search(proc.stdout + proc.stderr):
            pytest.skip(f"cannot {what} here: {_tail(proc, 3)}")
        pytest.fail(f"pip could not {what}:\n{_tail(proc, 30)}")


def _torch_pin() -> str:
    for line in CONSTRAINTS.read_text().splitlines():
        if line.strip().startswith("torch"):
            return line.split("#")[0].strip()
    pytest.skip("constraints.txt pins no torch")


def _build_wheel(work: Path) -> Path:
    src = work / "src"
    src.mkdir()
    for name in SOURCES:
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, src / name, ignore=shutil.ignore_patterns(
                "__pycache__", "*.pyc", "*.egg-info", "build"))
        else:
            shutil.copy2(path, src / name)
    # build with this interpreter's setuptools when it is recent enough (no network), else
    # let pip fetch the build requirements
    local = _run([sys.executable, "-c", "import setuptools, wheel; "
                  "assert int(setuptools.__version__.split('.')[0]) >= 77"], cwd=work)
    isolation = [] if local.returncode else ["--no-build-isolation"]
    out = work / "dist"
    proc = _run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", *isolation,
                 "-w", str(out), str(src)], cwd=work)
    wheels = sorted(out.glob("ivos_bench-*.whl"))
    if proc.returncode != 0 or len(wheels) != 1:
        pytest.skip(f"cannot build the wheel here: {_tail(proc, 3)}")
    return wheels[0]


@dataclass(frozen=True)
class Env:
    """The built wheel and the venv that has its dependencies."""

    wheel: Path
    python: Path
    work: Path


@pytest.fixture(scope="module")
def venv(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Env]:
    work = tmp_path_factory.mktemp("wheel")
    wheel = _build_wheel(work)
    proc = _run([sys.executable, "-m", "venv", str(work / "venv")], cwd=work, timeout=300)
    if proc.returncode != 0:
        pytest.skip(f"cannot create a virtual environment here: {_tail(proc, 3)}")
    python = work / "venv" / ("Scripts" if os.name == "nt" else "bin") / "python"
    # torch first, from local files only: the CPU build on disk, never a CUDA download
    # (its own dependencies come with the wheel's below)
    _pip(python, ["install", "-q", "--no-index", "--no-deps", "-c", str(CONSTRAINTS),
                  _torch_pin()],
         cwd=work, what=f"install {_torch_pin()} from local files (a CPU build)")
    _pip(python, ["install", "-q", "-c", str(CONSTRAINTS), str(wheel)], cwd=work,
         what="install the wheel's dependencies")
    yield Env(wheel, python, work)


def _clean_env(home: Path, **extra: str) -> dict[str, str]:
    """The environment of a user outside the checkout: no PYTHONPATH, a temporary home for
    ivos-bench's user folders."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "PYTHONNOUSERSITE", "PYTHONUSERBASE", "VIRTUAL_ENV",
                        "IVOS_BENCH_LEADERBOARD", "IVOS_BENCH_CACHE")}
    env.update(XDG_DATA_HOME=str(home / "data"), XDG_CACHE_HOME=str(home / "cache"),
               IVOS_BENCH_CACHE=str(home / "demo"), **extra)
    return env


def _use_it(cli: Path, env: dict[str, str], cwd: Path, site: Path) -> None:
    """Every verb a user runs, from ``cwd`` (outside the checkout); ``site`` is where the
    package must be imported from."""
    cwd.mkdir(parents=True)

    def ok(*args: str) -> str:
        proc = _run([str(cli), *args], cwd=cwd, env=env, timeout=600)
        assert proc.returncode == 0, f"ivos-bench {' '.join(args)}:\n{_tail(proc, 30)}"
        assert "Traceback" not in proc.stderr
        return proc.stdout

    assert ok("--version").strip() == f"ivos-bench {ivos_bench.__version__}"  # no git here
    paths = json.loads(ok("info", "--paths", "--json"))
    package = Path(paths["package"]["path"])
    assert package.is_relative_to(site) and not package.is_relative_to(ROOT), package
    for name in ("shipped splits", "shipped leaderboard"):
        assert Path(paths[name]["path"]).is_relative_to(package) and paths[name]["exists"]
    data = Path(env["XDG_DATA_HOME"])
    assert paths["user leaderboard"]["path"] == str(data / "ivos-bench" / "leaderboard")

    demo = ok("demo", "--preset", "tiny", "--segmenter", "baseline", "-o", "demo")
    assert "leaderboard: 1 measured entries" in demo
    listed = ok("segmenters")
    assert all(name in listed for name in ("baseline", "motadapt-discrete", "all-foreground"))
    shown = ok("leaderboard", "show", "--dataset", "ivos", "--split", "scale")
    assert "MotAdapt-2" in shown and "14.5" in shown  # the shipped reported entries
    added = ok("leaderboard", "add", "demo/runs/baseline", "--name", "Mine")
    assert str(data / "ivos-bench" / "leaderboard") in added
    mine = ok("leaderboard", "show", "--dataset", "ivos-synth-tiny")
    assert "Mine" in mine

    assert "fingerprint" in ok("index", "demo/world", "-o", "w.index")
    ok("run", "w.index", "--segmenter", "baseline", "--protocol", "hri", "--instance",
       "bottle1", "-o", "run")
    run = json.loads((cwd / "run" / "run.json").read_text())
    assert run["status"] == "complete" and run["ivos_bench_version"] == ivos_bench.__version__
    assert run["ivos_bench_commit"] is None
    scored = ok("evaluate", "w.index", "--results", "run/predictions", "--protocol", "hri",
                "--instance", "bottle1")
    assert "Split" in scored and "mIoU" in scored and "scale" in scored
    ok("view", "w.index", "--instance", "bottle1", "--run", "run", "--save", "b1.rrd")
    assert (cwd / "b1.rrd").stat().st_size > 0


def test_wheel_in_a_fresh_venv_works_from_anywhere(venv: Env) -> None:
    home = venv.work / "home-venv"
    site = Path(_run([str(venv.python), "-c", "import sysconfig; print(sysconfig.get_paths()"
                      "['purelib'])"], cwd=venv.work).stdout.strip())
    _use_it(venv.python.parent / "ivos-bench", _clean_env(home), venv.work / "cwd-venv", site)


def test_wheel_installed_with_pip_user_works_from_anywhere(venv: Env) -> None:
    """The same wheel, ``pip install --user`` into a temporary PYTHONUSERBASE. The venv
    keeps the dependencies; it is switched to see system site-packages, as a
    ``--system-site-packages`` venv does, because only then does Python enable the user
    site (and pip allow ``--user``)."""
    _pip(venv.python, ["uninstall", "-q", "-y", "ivos-bench"], cwd=venv.work,
         what="uninstall the venv's ivos-bench")
    cfg = venv.python.parents[1] / "pyvenv.cfg"
    cfg.write_text(re.sub(r"include-system-site-packages\s*=\s*false",
                          "include-system-site-packages = true", cfg.read_text()))
    userbase = venv.work / "userbase"
    home = venv.work / "home-user"
    env = _clean_env(home, PYTHONUSERBASE=str(userbase))
    _pip(venv.python, ["install", "-q", "--user", "--no-deps", str(venv.wheel)], cwd=venv.work,
         what="install the wheel with --user", env=env)
    site = Path(_run([str(venv.python), "-c", "import site; print(site.getusersitepackages())"],
                     cwd=venv.work, env=env).stdout.strip())
    assert site.is_relative_to(userbase), site
    cli = userbase / ("Scripts" if os.name == "nt" else "bin") / "ivos-bench"
    _use_it(cli, env, venv.work / "cwd-user", site)
