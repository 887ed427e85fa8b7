"""The ``ivos-bench`` command line: a thin click layer over the library.

Verbs are loaded lazily from :data:`VERBS` so that ``ivos-bench --help`` imports no
verb module (and so no numpy/torch/rerun). To add a verb: write
``ivos_bench/cli/<verb>.py`` with a click command and add one line to ``VERBS``.
Plugins add verbs through the ``ivos_bench.commands`` entry-point group
(:mod:`ivos_bench.cli.plugins`, docs/plugins.md), listed and loaded just as lazily.

The library never prints: its warnings and progress lines are records of the
``ivos_bench`` loggers, which the CLI shows on stderr for the length of a command
(:class:`StderrLogHandler`: ``warning: <message>``, progress lines as they are).
"""

from __future__ import annotations

import importlib
import logging
import sys
from collections.abc import Sequence

import click

from ivos_bench.cli.plugins import load_verb, origin, plugin_verbs, warn_ignored
from ivos_bench.errors import IvosError

#: verb -> ("module:attribute", one-line summary shown by --help). Keep sorted by workflow.
VERBS: dict[str, tuple[str, str]] = {
    "demo": ("ivos_bench.cli.demo:demo",
        "Run the end-to-end demo on the synthetic world."),
    "synth": ("ivos_bench.cli.synth:synth",
        "Write a synthetic IVOS world in the real formats."),
    "validate": ("ivos_bench.cli.validate:validate",
        "Check VIA annotations, frames and sessions."),
    "convert": ("ivos_bench.cli.convert:convert",
        "Convert a VIA file to VIA 2, VIA 3 or COCO (RLE masks)."),
    "index": ("ivos_bench.cli.index:index",
        "Build the unified Parquet index of a dataset folder."),
    "info": ("ivos_bench.cli.info:info",
        "Summarize an index: sequences, frames, trajectories."),
    "export": ("ivos_bench.cli.export:export",
        "Export an index (or a selection) to DAVIS or COCO."),
    "segmenters": ("ivos_bench.cli.segmenters:segmenters",
        "List installed segmenters."),
    "run": ("ivos_bench.cli.run:run",
        "Run a segmenter under a protocol into RUN_DIR."),
    "live": ("ivos_bench.cli.live:live",
        "Teach a segmenter on a camera or video stream; record it."),
    "evaluate": ("ivos_bench.cli.evaluate:evaluate",
        "Score results or a submission: J, F, mIoU, FBMS."),
    "leaderboard": ("ivos_bench.cli.leaderboard:leaderboard",
        "Add runs to the leaderboard, rank them, render pages."),
    "submit": ("ivos_bench.cli.submit:submit",
        "Check a run and pack it as a submission zip."),
    "view": ("ivos_bench.cli.view:view",
        "Browse sequences, ground truth and runs in rerun."),
}

_state = {"debug": False}


class StderrLogHandler(logging.Handler):
    """Library log records on stderr as the CLI prints its own lines: a warning (or
    worse) as ``warning: <message>`` (``error: ``, ...), information (a run's unit lines)
    as the bare message. Written through click, so a test's captured stderr gets them."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            message = record.getMessage()
            if record.levelno >= logging.WARNING:
                message = f"{record.levelname.lower()}: {message}"
            click.echo(message, err=True)
        except Exception:
            self.handleError(record)


def show_library_logs(ctx: click.Context, debug: bool) -> None:
    """Show the ``ivos_bench`` loggers' records (INFO and up; DEBUG with ``debug``) on
    stderr until ``ctx`` closes, then restore the logger as it was."""
    logger = logging.getLogger("ivos_bench")
    handler, level = StderrLogHandler(), logger.level
    logger.addHandler(handler)
    logger.setLevel(logging.DEBUG if debug else logging.INFO)

    def restore() -> None:
        logger.removeHandler(handler)
        logger.setLevel(level)

    ctx.call_on_close(restore)


def _print_version(ctx: click.Context, _param: click.Parameter, value: bool) -> None:
    if value and not ctx.resilient_parsing:
        from ivos_bench.version import version_line

        click.echo(version_line())
        ctx.exit()


class LazyGroup(click.Group):
    """A click group of the core :data:`VERBS` and the plugin verbs, each imported only
    when invoked. A plugin verb that cannot be used is an :class:`IvosError`."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return [*VERBS, *plugin_verbs(VERBS).verbs]

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in VERBS:
            plugins = plugin_verbs(VERBS)
            if cmd_name in plugins.ignored:
                raise IvosError(plugins.ignored[cmd_name])
            ep = plugins.verbs.get(cmd_name)
            return None if ep is None else load_verb(cmd_name, ep)
        target, _ = VERBS[cmd_name]
        module_name, attr = target.split(":")
        command = getattr(importlib.import_module(module_name), attr)
        assert isinstance(command, click.Command)
        return command

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        rows = [(name, summary) for name, (_, summary) in VERBS.items()]
        with formatter.section("Commands"):
            formatter.write_dl(rows)
        plugins = plugin_verbs(VERBS)
        warn_ignored(plugins)
        if plugins.verbs:
            with formatter.section("Plugin commands (see ivos-bench VERB --help)"):
                formatter.write_dl([(name, origin(ep)) for name, ep in plugins.verbs.items()])


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--version", is_flag=True, expose_value=False, is_eager=True,
              callback=_print_version,
              help="Show the version (and, in a checkout, the git commit) and exit.")
@click.option("--debug", is_flag=True, help="Show full tracebacks on errors.")
@click.pass_context
def cli(ctx: click.Context, debug: bool) -> None:
    """ivos-bench: the IVOS dataset toolkit and benchmark harness.

    Load VIA annotations and IVOS/DAVIS layouts into one Parquet index, run segmenters
    under the benchmark protocols, score them with DAVIS-exact J and F, and browse it all
    in rerun. See `ivos-bench VERB --help` for each verb.
    """
    _state["debug"] = debug
    show_library_logs(ctx, debug)


def main(argv: Sequence[str] | None = None) -> None:
    """Console-script entry point: one clear error line and a non-zero exit, no traceback
    unless ``--debug``."""
    args = list(sys.argv[1:] if argv is None else argv)
    _state["debug"] = "--debug" in args
    try:
        cli.main(args=args, prog_name="ivos-bench", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("Aborted.", err=True)
        sys.exit(130)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except click.ClickException as exc:
        if _state["debug"]:
            raise
        exc.show()
        sys.exit(exc.exit_code)
    except IvosError as exc:
        if _state["debug"]:
            raise
        click.echo(f"error: {exc}", err=True)
        sys.exit(exc.exit_code)
    except KeyboardInterrupt:
        if _state["debug"]:
            raise
        click.echo("Interrupted.", err=True)
        sys.exit(130)
    except Exception as exc:  # an unexpected failure is still one line without --debug
        if _state["debug"]:
            raise
        click.echo(f"internal error: {type(exc).__name__}: {exc} "
                   "(run with --debug for the traceback)", err=True)
        sys.exit(1)
    sys.exit(0)
