"""Bundled segmenters, registered in the ``ivos_bench.segmenters`` entry-point group."""
