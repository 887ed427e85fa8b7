"""Reading a results folder: the DAVIS results layout ``<sequence_id>/<name>.png``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ivos_bench.errors import InputUnreadable, IvosError


def prediction_path(results_dir: Path, sequence_id: str, name: str) -> Path:
    """Where the prediction of frame ``name`` of ``sequence_id`` lies in a results folder."""
    return results_dir.joinpath(*sequence_id.split("/"), f"{name}.png")


def read_prediction(path: Path) -> NDArray[np.generic]:
    """A predicted label map: palette indices of an indexed PNG, or the grey values.

    Indexed (``P``), 8/16-bit grey (``L``, ``I;16``) and 1-bit PNGs are read as (H, W)
    integer or bool arrays; colour PNGs are refused (their colours are not object ids).
    """
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            mode = im.mode
            if mode in ("P", "L", "1", "I;16", "I"):
                arr = np.asarray(im)
            else:
                raise IvosError(f"is a {mode} image; a prediction must be an indexed (palette) "
                                "or grey PNG whose values are object ids", file=path)
    except FileNotFoundError as exc:
        raise InputUnreadable("prediction file not found", file=path) from exc
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        raise InputUnreadable(f"cannot read the PNG: {exc}", file=path) from exc
    if mode == "I" and (arr.min() < 0 or arr.max() > 65535):
        raise IvosError("has pixel values outside 0..65535", file=path)
    return arr
