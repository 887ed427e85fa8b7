"""Reading a results folder: the DAVIS results layout ``<sequence_id>/<name>.png``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray


def prediction_path(results_dir: Path, sequence_id: str, name: str) -> Path:
    """Where the prediction of frame ``name`` of ``sequence_id`` lies in a results folder."""
    return results_dir.joinpath(*sequence_id.split("/"), f"{name}.png")


def read_prediction(path: Path) -> NDArray[np.generic]:
    """A predicted label map, uint8 (H, W): palette indices of an indexed PNG or the grey
    values (``ivos_bench.masks.read_label_png``); colour PNGs raise IvosError."""
    from ivos_bench.masks import read_label_png

    return read_label_png(path)
