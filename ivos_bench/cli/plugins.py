"""CLI verbs contributed by plugins through the ``ivos_bench.commands`` entry-point group
(docs/plugins.md): ``name = "package.module:click_command"``.

Listing them reads only entry-point metadata, so ``ivos-bench --help`` imports no plugin;
a verb's module is imported when that verb runs. A name that a core verb (or a second
plugin) already has is ignored, with a warning line saying so.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass, field
from importlib import metadata

import click

from ivos_bench.errors import IvosError

#: The entry-point group plugins register CLI verbs in.
COMMAND_GROUP = "ivos_bench.commands"


@dataclass(frozen=True)
class PluginVerbs:
    """The usable plugin verbs (name -> entry point, sorted by name) and one warning line
    per registration that is ignored, by verb name."""

    verbs: dict[str, metadata.EntryPoint] = field(default_factory=dict)
    ignored: dict[str, str] = field(default_factory=dict)


def origin(ep: metadata.EntryPoint) -> str:
    """Where a registration comes from: ``module:attr`` and the distribution, when known."""
    dist = getattr(ep, "dist", None)
    name = getattr(dist, "name", None)
    return f"{ep.value} (from {name})" if name else ep.value


def plugin_verbs(core: Collection[str]) -> PluginVerbs:
    """The verbs registered in :data:`COMMAND_GROUP`, less those whose name is in ``core``
    or registered more than once (those are in ``ignored``). Imports no plugin."""
    by_name: dict[str, list[metadata.EntryPoint]] = {}
    for ep in metadata.entry_points(group=COMMAND_GROUP):
        by_name.setdefault(ep.name, []).append(ep)
    found = PluginVerbs()
    for name in sorted(by_name):
        eps = by_name[name]
        if name in core:
            found.ignored[name] = (f"plugin verb {name!r} of {origin(eps[0])} is ignored: "
                                   f"{name!r} is a core verb")
        elif len(eps) > 1:
            found.ignored[name] = (f"plugin verb {name!r} is ignored: it is registered by "
                                   f"{' and '.join(origin(ep) for ep in eps)}")
        else:
            found.verbs[name] = eps[0]
    return found


def warn_ignored(found: PluginVerbs) -> None:
    """One ``warning:`` line on stderr per ignored registration."""
    for line in found.ignored.values():
        click.echo(f"warning: {line}", err=True)


def load_verb(name: str, ep: metadata.EntryPoint) -> click.Command:
    """Import the plugin verb ``name``; :class:`IvosError` (chained to the cause) when it
    does not import or is not a click command."""
    try:
        command = ep.load()
    except Exception as exc:
        raise IvosError(f"cannot load the plugin verb {name!r} of {origin(ep)}: "
                        f"{type(exc).__name__}: {exc} (run with --debug for the traceback)"
                        ) from exc
    if not isinstance(command, click.Command):
        raise IvosError(f"the plugin verb {name!r} of {origin(ep)} is not a click command "
                        f"(got {type(command).__name__})")
    return command
