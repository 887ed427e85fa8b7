"""The benchmark harness: segmenter discovery, ``--param`` parsing, the run loop and its
executors (docs/plugins.md, docs/runs.md)."""

from __future__ import annotations

from ivos_bench.harness.discovery import ENTRY_POINT_GROUP, list_segmenters, resolve
from ivos_bench.harness.params import build_config, config_to_json, parse_param_args
from ivos_bench.harness.runner import RunResult, run_segmenter

__all__ = ["ENTRY_POINT_GROUP", "RunResult", "build_config", "config_to_json",
           "list_segmenters", "parse_param_args", "resolve", "run_segmenter"]
