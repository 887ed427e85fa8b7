"""Saving and loading network weights (``.pt`` files) and the bundled ``lite`` weights.

A weights file is a ``torch.save`` dict: ``format`` ("motadapt-weights"), ``kind``
(student/teacher), ``net`` (the NetConfig as a dict), ``state_dict`` and ``meta``
(how it was trained). It is loaded with ``weights_only=True``: no code runs on load.
"""

from __future__ import annotations

import io
from importlib.resources import as_file, files
from pathlib import Path
from typing import TYPE_CHECKING, Any

import torch

from baselines.motadapt.nets import NetConfig, Student, Teacher, build, preset
from ivos_bench.atomic import write_bytes
from ivos_bench.errors import InputUnreadable, IvosError

if TYPE_CHECKING:
    from importlib.resources.abc import Traversable

FORMAT = "motadapt-weights"


def bundled_weights(kind: str, config: str = "lite") -> Traversable:
    """The bundled weights file of ``kind`` (student/teacher) and ``config``, package data
    of ``baselines.motadapt`` read through :mod:`importlib.resources` (so any install kind,
    zipped ones included, has it); it may not exist (no bundled weights for ``config``)."""
    return files("baselines.motadapt").joinpath("weights", f"{kind}-{config}.pt")


def to_bytes(net: torch.nn.Module, kind: str, cfg: NetConfig,
             meta: dict[str, Any] | None = None) -> bytes:
    """Serialise ``net`` as a weights file."""
    buf = io.BytesIO()
    state = {k: v.detach().cpu().clone() for k, v in net.state_dict().items()}
    torch.save({"format": FORMAT, "kind": kind, "net": cfg.to_dict(), "state_dict": state,
                "meta": dict(meta or {})}, buf)
    return buf.getvalue()


def save_weights(path: str | Path, net: torch.nn.Module, kind: str, cfg: NetConfig,
                 meta: dict[str, Any] | None = None) -> None:
    """Write ``net``'s weights to ``path`` atomically."""
    write_bytes(path, to_bytes(net, kind, cfg, meta))


def read_weights(path: str | Path) -> dict[str, Any]:
    """The raw dict of a weights file; InputUnreadable if missing or not a weights file."""
    path = Path(path)
    if not path.is_file():
        raise InputUnreadable("weights file not found", file=path)
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        raise InputUnreadable(f"not a readable torch weights file ({type(exc).__name__})",
                              file=path) from exc
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise InputUnreadable(f"not a MotAdapt weights file (no format={FORMAT!r})", file=path)
    return data


def load_net(path: str | Path, kind: str) -> Student | Teacher:
    """The ``kind`` network stored in ``path``, in eval mode; IvosError when the file holds
    another kind or its tensors do not fit the stored shape."""
    data = read_weights(path)
    if data.get("kind") != kind:
        raise IvosError(f"holds {data.get('kind')!r} weights, expected {kind!r}", file=path)
    try:
        cfg = NetConfig.from_dict(data["net"])
        net = build(kind, cfg)
        net.load_state_dict(data["state_dict"])
    except (KeyError, TypeError, ValueError, RuntimeError) as exc:
        msg = f"weights do not fit the network: {exc}".splitlines()[0]
        raise IvosError(msg, file=path) from exc
    # how it was trained (its max_side sets the segmenters' default min_side)
    setattr(net, "meta", dict(data.get("meta") or {}))  # noqa: B010
    return net.eval()


def resolve(kind: str, weights: str, config: str) -> Student | Teacher:
    """``kind`` network from ``weights`` (a path) or, when empty, the bundled ``config``
    weights; a network of a config without bundled weights is refused."""
    if weights:
        return load_net(weights, kind)
    bundled = bundled_weights(kind, config)
    if not bundled.is_file():
        preset(config)  # unknown config name: ValueError with the choices
        raise IvosError(f"no bundled {kind} weights for config {config!r}: train them with "
                        f"`ivos-bench train {kind} --config {config}` and pass weights=PATH",
                        file=str(bundled))
    with as_file(bundled) as path:
        return load_net(path, kind)
