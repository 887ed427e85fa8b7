"""The version of ivos-bench, in a leaf module so that every layer can record it
(``ivos_bench.__version__`` is the same string)."""

from __future__ import annotations

__version__ = "0.1.0"
