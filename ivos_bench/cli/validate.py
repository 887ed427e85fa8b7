"""``ivos-bench validate PATH``: every problem in VIA annotations, with its location."""

from __future__ import annotations

import json
import sys
from collections import Counter

import click

from ivos_bench.cli.options import storage_options


@click.command("validate")
@click.argument("path", type=click.Path())
@click.option("--json", "as_json", is_flag=True, help="Print the problems and summary as JSON.")
@click.option("--strict", is_flag=True, help="Exit 1 on warnings too, not only on errors.")
@click.option("--max-lines", type=int, default=200, show_default=True,
              help="Print at most this many problems (0: all); the summary counts them all.")
@click.option("--schema", type=click.Choice(("auto", "ivos", "none")), default="auto",
              show_default=True, help="IVOS attribute checks (role, category, instance): "
              "auto runs them on files that declare or use those attributes; ivos always; "
              "none never. The generic checks always run.")
@click.option("--attribute-map", "attribute_map", metavar="FIELD=ATTR,...", default=None,
              help="Read the IVOS fields from other region attributes, e.g. "
              "category=class,instance=object_id,role=kind (wins over dataset.json's "
              "attribute_map field by field).")
@click.option("--workers", type=click.IntRange(min=1), default=1, show_default=True,
              help="Processes checking a dataset's sessions (same problems, same order).")
@storage_options
def validate(path: str, as_json: bool, strict: bool, max_lines: int, schema: str,
             attribute_map: str | None, workers: int) -> None:
    """Check a VIA file, a frames folder with its VIA file, an IVOS raw dataset root, or
    FBMS ground truth (a dataset root, a sequence folder or its Def.dat). PATH may be a
    URI (s3://bucket/dataset, gs://...): files are read one by one.

    Reports JSON/CSV syntax errors (line and column), malformed fields, degenerate or
    self-intersecting polygons, vertices outside the image, non-finite numbers, duplicate
    regions, unknown category/instance/role, annotations for frames not on disk,
    annotated-frame gaps and image sizes that disagree with session.json; duplicate JSON
    keys (both lines); VIA quirks that are read anyway as warnings (via-quirk). The IVOS
    attribute checks run on files that use the IVOS schema (--schema). FBMS: Def.dat
    syntax, missing or unreadable ground-truth files, frame numbers and counts, image
    sizes and codes that are no region (file and line).

    Exit status: 0 no errors (warnings allowed unless --strict), 1 problems found,
    2 some input could not be read at all.
    """
    from ivos_bench.annotations.schema import parse_attribute_map
    from ivos_bench.layouts.validate import validate_path

    amap = parse_attribute_map(attribute_map)
    problems = validate_path(path, progress=not as_json and sys.stderr.isatty(), schema=schema,
                             attribute_map=amap, workers=workers)
    by_sev = Counter(p.severity for p in problems)
    by_code = Counter((p.severity, p.code) for p in problems)
    if as_json:
        click.echo(json.dumps({"path": path, "problems": [p.to_dict() for p in problems],
                               "summary": {"errors": by_sev["error"],
                                           "warnings": by_sev["warning"],
                                           "by_code": {f"{s}:{c}": n for (s, c), n
                                                       in sorted(by_code.items())}}},
                              indent=1))
    else:
        shown = problems if max_lines <= 0 else problems[:max_lines]
        for p in shown:
            click.echo(f"{p.severity:7s} {p.location()}: {p.message} [{p.code}]")
        if len(shown) < len(problems):
            click.echo(f"... {len(problems) - len(shown)} more (use --max-lines 0 or --json)")
        if problems:
            click.echo("")
            click.echo(f"{'severity':8s}  {'problem':28s}  {'count':>6s}")
            for (sev, code), n in sorted(by_code.items()):
                click.echo(f"{sev:8s}  {code:28s}  {n:6d}")
        click.echo(f"{path}: {by_sev['error']} error(s), {by_sev['warning']} warning(s)")
    if any(p.code == "unreadable" for p in problems):
        sys.exit(2)
    if by_sev["error"] or (strict and by_sev["warning"]):
        sys.exit(1)
