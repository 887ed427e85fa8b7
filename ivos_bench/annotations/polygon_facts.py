"""What the validator checks of a polygon, computed for all polygons of a file at once.

:func:`segments_meet` answers for one polygon which pair of its non-adjacent edges meets
first (the reference, written plainly: a sweep over the edges' x extents).
:func:`polygon_facts` gives, for every polygon of a list, the same answers as the
per-polygon checks (distinct vertices, collinearity, repeated vertices, the first meeting
edge pair, the extent), in whole-array operations over all of them (their number grows
with the log of the longest monotone run, not with the polygons): on a file of a few
hundred polygons of ~240 vertices the per-polygon numpy calls, not the arithmetic, were
the cost. The meeting-edge search cuts each outline into monotone chains (x steps of one
sign, y steps too), whose non-adjacent edges cannot meet, and tests only the pairs of
edges of different chains whose boxes overlap, which are the pairs the sweep tests;
zig-zags (very many chains) take a grid of cells instead. Where a polygon is unusual
(fewer than 3 distinct vertices, every vertex on the line of the first two, non-finite
coordinates, a coordinate span that overflows, or on the grid very long edges) its answer
comes from the per-polygon code, so the answers are always those of the plain version.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: A meeting pair of edges: ("cross" | "touch", i, j), i < j; edge i runs from vertex i to i+1.
Meet = tuple[str, int, int]


@dataclass(frozen=True, slots=True)
class PolygonFacts:
    """``distinct``: distinct vertices, exact below 3 (3 means "3 or more"); the rest only
    where ``distinct >= 3``: ``collinear`` (zero area), ``repeated`` (consecutive repeated
    vertices), ``meet`` (the first meeting pair of the outline without its repeats; None
    when collinear or simple); ``extent``: (xmin, xmax, ymin, ymax) of the vertices."""

    distinct: int
    collinear: bool
    repeated: int
    meet: Meet | None
    extent: tuple[float, float, float, float]


def segments_meet(p: np.ndarray) -> Meet | None:
    """The first pair (i < j) of non-adjacent polygon edges that meet: ``("cross", i, j)``
    when two edges properly cross, else ``("touch", i, j)`` when edges only touch (a vertex
    on another edge, or collinear overlap), else None. Edge i runs from vertex i to i+1.

    Candidate pairs come from a sweep over the edges' x extents (then y extents), so the
    cost is O(n log n + pairs whose boxes overlap), not O(n^2)."""
    n = len(p)
    if n < 4:
        return None
    a, b = p, np.concatenate((p[1:], p[:1]))  # np.roll(p, -1, axis=0), without its wrapper
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    order = np.argsort(lo[:, 0], kind="stable")
    xmin_sorted = lo[order, 0]
    start = np.arange(1, n + 1)
    end = np.searchsorted(xmin_sorted, hi[order, 0], side="right")
    counts = np.maximum(end - start, 0)
    total = int(counts.sum())
    if total == 0:
        return None
    pos_i = np.repeat(np.arange(n), counts)
    offsets = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
    ei, ej = order[pos_i], order[start[pos_i] + offsets]
    gap = np.abs(ei - ej)
    keep = (gap > 1) & (gap != n - 1) \
        & (lo[ei, 1] <= hi[ej, 1]) & (lo[ej, 1] <= hi[ei, 1])
    ei, ej = np.minimum(ei[keep], ej[keep]), np.maximum(ei[keep], ej[keep])
    if ei.size == 0:
        return None

    def orient(e: np.ndarray, q: np.ndarray) -> np.ndarray:
        d, r = b[e] - a[e], q - a[e]
        return np.sign(d[:, 0] * r[:, 1] - d[:, 1] * r[:, 0])

    d1, d2 = orient(ei, a[ej]), orient(ei, b[ej])
    d3, d4 = orient(ej, a[ei]), orient(ej, b[ei])
    # boxes overlap, so collinear pairs (all four 0) overlap too: they touch
    for kind, hit in (("cross", (d1 * d2 < 0) & (d3 * d4 < 0)),
                      ("touch", (d1 * d2 <= 0) & (d3 * d4 <= 0))):
        if hit.any():
            k = np.lexsort((ej[hit], ei[hit]))[0]
            return (kind, int(ei[hit][k]), int(ej[hit][k]))
    return None


def distinct_vertices(pts: np.ndarray) -> int:
    """How many distinct vertices ``pts`` (N, 2) has, exact below 3 (3 means "3 or more"):
    two equality passes against the first vertex and the first other one, ``np.unique``
    only for the few polygons with fewer than 3."""
    if len(pts) < 3:
        return len(np.unique(pts, axis=0)) if len(pts) else 0
    other = np.logical_or.reduce(pts != pts[0], axis=1)
    if other.any():
        third = other & np.logical_or.reduce(pts != pts[int(other.argmax())], axis=1)
        if third.any():
            return 3
    return len(np.unique(pts, axis=0))


def collinear(pts: np.ndarray) -> bool:
    """Whether every vertex lies on one line (the polygon has zero area)."""
    rel = pts - pts[0]
    return not np.any(rel[:, 0] * rel[1:2, 1] - rel[:, 1] * rel[1:2, 0]) \
        and not np.any(rel[:, 0] * rel[:, None, 1] - rel[:, 1] * rel[:, None, 0])


def without_repeats(pts: np.ndarray) -> np.ndarray:
    """``pts`` without the vertices equal to the one before (cyclically; one is kept)."""
    keep = np.logical_or.reduce(pts != np.concatenate((pts[-1:], pts[:-1])), axis=1)
    return pts[keep] if keep.any() else pts[:1]


def facts_of(pts: np.ndarray) -> PolygonFacts:
    """The facts of one polygon, computed on its own (the reference of :func:`polygon_facts`)."""
    extent = _extent(pts)
    distinct = distinct_vertices(pts)
    if distinct < 3:
        return PolygonFacts(distinct, False, 0, None, extent)
    clean = without_repeats(pts)
    flat = collinear(pts)
    return PolygonFacts(distinct, flat, len(pts) - len(clean),
                        None if flat else segments_meet(clean), extent)


def _extent(pts: np.ndarray) -> tuple[float, float, float, float]:
    if not len(pts):
        return (0.0, 0.0, 0.0, 0.0)
    return (float(pts[:, 0].min()), float(pts[:, 0].max()), float(pts[:, 1].min()),
            float(pts[:, 1].max()))


def polygon_facts(polys: list[np.ndarray]) -> list[PolygonFacts]:
    """:func:`facts_of` of each polygon (N_k, 2) of ``polys``, the same answers, computed
    for all at once (module docstring). Coordinates near the float limits overflow in the
    area and orientation terms; the answers allow for it, so numpy's warnings are off."""
    out: list[PolygonFacts | None] = [None] * len(polys)
    usual = [k for k, p in enumerate(polys)
             if len(p) >= 3 and p.dtype == np.float64 and p.shape[1:] == (2,)]
    with np.errstate(over="ignore", invalid="ignore"):
        for k in set(range(len(polys))) - set(usual):
            out[k] = facts_of(polys[k])
        if usual:
            for k, f in zip(usual, _usual_facts([polys[k] for k in usual]), strict=True):
                out[k] = f if f is not None else facts_of(polys[k])
    assert all(f is not None for f in out)
    return out  # type: ignore[return-value]


def _usual_facts(polys: list[np.ndarray]) -> list[PolygonFacts | None]:
    """Facts of float64 polygons of 3 or more vertices; None where the polygon takes the
    per-polygon path (a non-finite coordinate, fewer than 3 distinct vertices, or every
    vertex on the line of the first two)."""
    ns = np.array([len(p) for p in polys], np.intp)
    first = np.concatenate(([0], np.cumsum(ns)[:-1])).astype(np.intp)
    pts = np.concatenate(polys, out=np.empty((int(ns.sum()), 2)))  # C order (the reader's
    # points are in F order; rows are what the meeting-edge search takes)
    x, y = pts[:, 0], pts[:, 1]
    if not np.isfinite(pts).all():
        finite = np.logical_and.reduceat(np.isfinite(pts).all(axis=1), first)
        out: list[PolygonFacts | None] = [None] * len(polys)
        fin = np.flatnonzero(finite).tolist()
        if fin:
            for k, f in zip(fin, _usual_facts([polys[k] for k in fin]), strict=True):
                out[k] = f
        return out
    pid = np.repeat(np.arange(len(polys)), ns)
    # a vertex off the line through the first two (as collinear() computes it) makes the
    # polygon usual: it differs from both (their own terms are 0 or, on overflow, NaN,
    # which counts as on the line here), and they differ (else every term is 0 or NaN),
    # so there are 3 distinct vertices and the area is not 0
    rx, ry = x - np.repeat(x[first], ns), y - np.repeat(y[first], ns)
    second = first + 1
    off_line = np.abs(rx * np.repeat(ry[second], ns) - ry * np.repeat(rx[second], ns)) > 0
    fine = np.logical_or.reduceat(off_line, first)
    # repeats: a vertex equal to the one before, cyclically (as complex: both coordinates)
    z = pts.view(np.complex128)[:, 0]
    keep = np.empty(len(z), bool)
    keep[1:] = z[1:] != z[:-1]
    keep[first] = z[first] != z[first + ns - 1]
    kept = np.add.reduceat(keep, first, dtype=np.intp)
    xmin, xmax = np.minimum.reduceat(x, first), np.maximum.reduceat(x, first)
    ymin, ymax = np.minimum.reduceat(y, first), np.maximum.reduceat(y, first)
    cleans = np.flatnonzero(fine)
    # the outlines without repeats (np.compress: boolean indexing of rows is much slower)
    meets = _meets_packed(np.compress(fine[pid] & keep, pts, axis=0), kept[fine])
    out = [None] * len(polys)
    for k, rep, meet, ext in zip(cleans.tolist(), (ns - kept)[fine].tolist(), meets,
                                 np.stack((xmin, xmax, ymin, ymax), axis=1)[fine].tolist(),
                                 strict=True):
        out[k] = PolygonFacts(3, False, rep, meet, tuple(ext))
    return out


def _pairs_in_groups(key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions (p, q), p < q, of every pair of entries of the sorted ``key`` that are equal."""
    total = len(key)
    bounds = np.flatnonzero(key[1:] != key[:-1]) + 1
    sizes = np.diff(np.concatenate(([0], bounds, [total])))
    ends = np.repeat(np.concatenate((bounds, [total])), sizes)
    start = np.arange(1, total + 1)
    counts = ends - start
    pos = np.repeat(np.arange(total), counts)
    m = int(counts.sum())
    off = np.arange(m) - np.repeat(np.cumsum(counts) - counts, counts)
    return pos, start[pos] + off


#: A polygon whose edges' boxes cover more grid cells than this many per edge (long edges
#: against a short mean) is swept on its own.
_CELLS_PER_EDGE = 16


def _meets_packed(pts: np.ndarray, ns: np.ndarray) -> list[Meet | None]:
    """:func:`segments_meet` of each polygon of ``pts`` (finite float64, no repeated
    vertex; the polygons one after another, ``ns`` vertices each), the same answers.

    Each outline is cut into chains of consecutive edges whose x steps have one sign (or
    are 0) and whose y steps too: along a chain the vertices move into one closed
    quadrant, so the boxes of two non-adjacent edges of it are disjoint (they would share
    a corner only if a vertex repeated) and the sweep never tests them, and the box of
    any run of its edges is the box of the run's two end vertices. The candidates are the
    pairs of edges of different chains whose boxes overlap: pairs of chains from a sweep
    over their x extents, kept when their boxes overlap (and, for chains that follow each
    other, when more than their shared corner does); then both runs of each pair are cut
    into parts and the pairs of parts whose boxes overlap kept, down to a few edges each,
    whose pairs are filtered by their own boxes: exactly the pairs the sweep tests.
    Polygons with more pairs of chains than ``_CHAIN_PAIRS_PER_EDGE`` allows (zig-zags)
    take the grid of :func:`_meets_grid`, those whose coordinate span overflows
    :func:`segments_meet`."""
    out: list[Meet | None] = [None] * len(ns)
    todo = np.flatnonzero(ns >= 4)  # a triangle has no non-adjacent edges
    if not todo.size:
        return out
    if todo.size < len(ns):
        pts, ns = np.compress(np.repeat(ns >= 4, ns), pts, axis=0), ns[todo]
    n_poly = len(ns)
    first = np.concatenate(([0], np.cumsum(ns)[:-1])).astype(np.intp)
    x, y = pts[:, 0], pts[:, 1]
    total_edges = len(x)
    pid = np.repeat(np.arange(n_poly), ns)
    nxt = np.arange(1, total_edges + 1)
    nxt[first + ns - 1] = first  # each polygon's last edge closes it
    pts2 = pts.take(nxt, axis=0)  # take: row fancy indexing is several times slower
    x2, y2 = pts2[:, 0], pts2[:, 1]
    # a chain ends before an edge whose x (or y) step has the other sign than the last
    # non-zero x (or y) step before it in the polygon (sometimes earlier than needed)
    start = np.repeat(first, ns)
    brk = np.zeros(total_edges, bool)
    brk[first] = True
    for a, b in ((x, x2), (y, y2)):
        moves = (a != b).nonzero()[0]
        up = b[moves] > a[moves]
        turn = (up[1:] != up[:-1]) & (start[moves[1:]] <= moves[:-1])  # same polygon
        brk[moves[1:][turn]] = True
    cs = np.flatnonzero(brk)
    n_chain = len(cs)
    ce = np.append(cs[1:], total_edges)
    # the box of a run of a chain is the elementwise min (lo) and max (hi) of these rows
    # of its end vertices; two boxes overlap exactly when lo_1 <= hi_2 in all 4 columns
    z = pts.view(np.complex128)[:, 0]  # (x, y) and (-x, -y) side by side, fast
    w = np.stack((z, -z), axis=1).view(np.float64)
    p, q = w.take(cs, axis=0), w.take(nxt[ce - 1], axis=0)
    clo, chi = np.minimum(p, q), np.maximum(p, q)
    cpoly = pid[cs]
    pchain = np.searchsorted(cs, first)  # each polygon's first chain
    pnum = np.diff(np.append(pchain, n_chain))
    # the pairs of chains of one polygon whose x extents overlap, by a sweep over a key
    # that orders (polygon, x) without separating equal x (a monotone map: all the pairs,
    # maybe a few more), then those whose boxes overlap, as (a, b), a < b
    pxmin = np.minimum.reduceat(x, first)
    span = np.maximum.reduceat(x, first) - pxmin
    yspan = np.maximum.reduceat(y, first) - np.minimum.reduceat(y, first)
    # the key needs a finite span (> 0: the polygon has area), and so does the grid
    alone = ~((span > 0) & (span < np.inf) & (yspan < np.inf))
    grid = alone.copy()
    # key: 4 * polygon + (x - its xmin) / its span, in [4 p, 4 p + 1] (0 where alone)
    span, lone = np.where(alone, 1.0, span)[cpoly], alone[cpoly]
    base = 4.0 * cpoly
    key = base + np.where(lone, 0.0, (clo[:, 0] - pxmin[cpoly]) / span)
    order = np.argsort(key, kind="stable")
    key = key[order]
    reach = np.searchsorted(
        key, (base + np.where(lone, 0.0, (chi[:, 0] - pxmin[cpoly]) / span))[order], "right")
    later = reach - np.arange(1, n_chain + 1)
    # (the order keeps each polygon's chains where they were: cpoly is also theirs)
    grid |= np.bincount(cpoly, later, n_poly) > _CHAIN_PAIRS_PER_EDGE * ns
    later = np.where(grid[cpoly], 0, later)
    pos = np.repeat(np.arange(n_chain), later)
    ca = order[pos]
    cb = order[pos + 1 + np.arange(len(pos)) - np.repeat(np.cumsum(later) - later, later)]
    ca, cb = np.minimum(ca, cb), np.maximum(ca, cb)
    meet = _overlap(clo.take(ca, axis=0), chi.take(cb, axis=0))
    ca, cb = ca[meet], cb[meet]
    a0, na, b0, nb = cs[ca], ce[ca] - cs[ca], cs[cb], ce[cb] - cs[cb]
    # chains that follow each other share a vertex, so their boxes always overlap; their
    # only pair of edges there is adjacent: when the rest of each chain misses the other's
    # box, no pair of them is a candidate (most junctions)
    pa = cpoly[ca]
    ends = pchain[pa] + pnum[pa] - 1
    follow = cb == ca + 1
    wrap = (ca == pchain[pa]) & (cb == ends)  # the last chain closes onto the first
    one = follow != wrap  # (2 chains meet at both ends: left to the parts below)
    if one.any():
        # the rest of A: all but its last edge (follow) or its first (wrap); B the other way
        # (an empty rest, of a 1-edge chain, gives a box that is not used)
        ra0 = np.minimum(np.where(follow, a0, a0 + 1), total_edges - 1)
        rb0 = np.minimum(np.where(follow, b0 + 1, b0), total_edges - 1)
        lo_a = _run_lo_hi(w, nxt, ra0, ra0 + na - 1)[0]
        hi_b = _run_lo_hi(w, nxt, rb0, rb0 + nb - 1)[1]
        clean = one & ((na == 1) | ~_overlap(lo_a, chi.take(cb, axis=0))) \
            & ((nb == 1) | ~_overlap(clo.take(ca, axis=0), hi_b))
        rest = ~clean
        a0, na, b0, nb = a0[rest], na[rest], b0[rest], nb[rest]
    leaves: list[tuple[np.ndarray, ...]] = []
    budget = _CROSS_PER_EDGE * total_edges
    cut = np.arange(_PARTS + 1)[:, None]
    while True:
        pairs = na * nb
        if pairs.sum() <= budget:  # few enough: all pairs of edges of these runs
            leaves.append((a0, na, b0, nb))
            break
        leaf = pairs <= _LEAF_PAIRS
        if leaf.any():
            leaves.append((a0[leaf], na[leaf], b0[leaf], nb[leaf]))
            inner = ~leaf
            a0, na, b0, nb = a0[inner], na[inner], b0[inner], nb[inner]
        # both runs cut into _PARTS parts (some empty when a run is shorter): the pairs
        # of parts whose boxes overlap
        ai, bi = a0 + na * cut // _PARTS, b0 + nb * cut // _PARTS  # (parts + 1, k) bounds
        # the vertices at the bounds: the first of each part's first edge, then the last
        va, vb = ai.copy(), bi.copy()
        va[-1], vb[-1] = nxt[ai[-1] - 1], nxt[bi[-1] - 1]
        va = w.take(va.ravel(), axis=0).reshape(_PARTS + 1, -1, 4)
        vb = w.take(vb.ravel(), axis=0).reshape(_PARTS + 1, -1, 4)
        lo = np.minimum(va[:-1], va[1:])[:, None]
        hi = np.maximum(vb[:-1], vb[1:])[None, :]
        la, lb = ai[1:] - ai[:-1], bi[1:] - bi[:-1]
        keep = ((lo <= hi).view(np.uint32)[..., 0] == 0x01010101) \
            & (la > 0)[:, None] & (lb > 0)[None, :]
        pa, pb, run = keep.nonzero()  # part of A, part of B, pair of runs
        a0, na, b0, nb = ai[pa, run], la[pa, run], bi[pb, run], lb[pb, run]
    la0, lna, lb0, lnb = (np.concatenate(c) for c in zip(*leaves, strict=True))
    cnt = lna * lnb
    run = np.repeat(np.arange(len(cnt)), cnt)
    off = np.arange(len(run)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    lnb = lnb[run]
    ei, ej = la0[run] + off // lnb, lb0[run] + off % lnb
    gap = ej - ei  # the runs of a pair: the first of an earlier chain
    near = (gap > 1) & (gap != ns[pid[ei]] - 1)
    ei, ej = ei[near], ej[near]
    p, q = w.take(ei, axis=0), w.take(nxt[ei], axis=0)
    r, t = w.take(ej, axis=0), w.take(nxt[ej], axis=0)
    near = _overlap(np.minimum(p, q), np.maximum(r, t))
    _first_meets(out, todo, first, pid, ei[near], ej[near], pts, pts2)
    for g in np.flatnonzero(alone).tolist():
        out[int(todo[g])] = segments_meet(pts[first[g]:first[g] + ns[g]])
    grid &= ~alone
    if grid.any():
        rest = np.flatnonzero(grid)
        others = _meets_grid(np.compress(grid[pid], pts, axis=0), ns[rest])
        for g, m in zip(rest.tolist(), others, strict=True):
            out[int(todo[g])] = m
    return out


def _run_lo_hi(w: np.ndarray, nxt: np.ndarray, s: np.ndarray,
               e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Box rows (lo, hi) of the runs [s, e) of edges of chains: those of their first and
    last vertices (for an empty run, a box not to be used)."""
    p, q = w.take(s, axis=0), w.take(nxt[e - 1], axis=0)
    return np.minimum(p, q), np.maximum(p, q)


def _overlap(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``(lo <= hi).all(axis=1)`` of (k, 4) rows, read as one 4-byte word per row (the
    reduction over 4 columns is slow)."""
    return (lo <= hi).view(np.uint32)[:, 0] == 0x01010101


def _orient_products(z: np.ndarray, z2: np.ndarray, ei: np.ndarray,
                     ej: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(d1 * d2, d3 * d4)`` of :func:`segments_meet` for the pairs (ei, ej) of edges from
    ``z`` to ``z2`` (complex points), with its arithmetic: crossing where both are < 0."""
    m = len(ei)
    e = np.concatenate((ei, ei, ej, ej))
    q = np.concatenate((z.take(ej), z2.take(ej), z.take(ei), z2.take(ei)))
    a, b = z.take(e), z2.take(e)
    ax, ay = a.real, a.imag
    dx, dy = b.real - ax, b.imag - ay
    d1, d2, d3, d4 = np.sign(dx * (q.imag - ay) - dy * (q.real - ax)).reshape(4, m)
    return d1 * d2, d3 * d4


def _first_meets(out: list[Meet | None], todo: np.ndarray, first: np.ndarray,
                 pid: np.ndarray, ei: np.ndarray, ej: np.ndarray, pts: np.ndarray,
                 pts2: np.ndarray) -> None:
    """Set ``out[todo[p]]`` of each polygon p with a meeting candidate pair (edges ``ei <
    ej``, packed indices; edge e from ``pts[e]`` to ``pts2[e]``) to its first meeting
    pair, crossings before touches, as :func:`segments_meet` computes and orders them."""
    if not ei.size:
        return
    # points as complex numbers: both coordinates in one contiguous gather
    z = np.ascontiguousarray(pts).view(np.complex128)[:, 0]
    z2 = np.ascontiguousarray(pts2).view(np.complex128)[:, 0]
    step = 1 << 16  # in slices, so that the temporaries of many candidates stay small
    p12, p34 = (np.concatenate(c) for c in zip(*(
        _orient_products(z, z2, ei[k:k + step], ej[k:k + step])
        for k in range(0, len(ei), step)), strict=True))
    cross = (p12 < 0) & (p34 < 0)
    hit = (p12 <= 0) & (p34 <= 0)  # a touch
    # a polygon's crossings if it has any, else its touches; the first by (i, j): packed,
    # ei * total + ej orders by polygon too
    total = len(pid)
    crossed = np.zeros(len(first), bool)
    crossed[pid[ei[cross]]] = True
    hit = np.where(crossed[pid[ei]], cross, hit)
    key = np.sort(ei[hit] * total + ej[hit])
    gi = key // total
    owner = pid[gi]
    lead = np.ones(len(owner), bool)
    lead[1:] = owner[1:] != owner[:-1]
    o, gi = owner[lead], gi[lead]
    for poly, a_, b_, c in zip(o.tolist(), (gi - first[o]).tolist(),
                               (key[lead] - gi * total - first[o]).tolist(),
                               crossed[o].tolist(), strict=True):
        out[int(todo[poly])] = ("cross" if c else "touch", a_, b_)


#: A polygon with more pairs of chains than this many per edge (a zig-zag) takes the grid.
_CHAIN_PAIRS_PER_EDGE = 8
#: A pair of runs is cut into _PARTS x _PARTS pairs of parts while it makes more than
#: _LEAF_PAIRS pairs of edges, and all pairs are cut until they make at most
#: _CROSS_PER_EDGE pairs of edges per edge of the file together (then every pair of edges
#: of them is a candidate; measured on traced outlines: flat around these values).
_PARTS = 4
_LEAF_PAIRS = 4
_CROSS_PER_EDGE = 0.1


def _meets_grid(pts: np.ndarray, ns: np.ndarray) -> list[Meet | None]:
    """:func:`segments_meet` of each polygon of ``pts`` (finite float64, no repeated
    vertex; the polygons one after another, ``ns`` vertices each), the same answers. Each
    polygon is laid on a grid of square cells (side: its mean edge extent); an edge is
    entered in every cell its box covers; the candidates are the pairs sharing a cell, each
    kept once, in the cell of their boxes' common lower corner, which both boxes cover when
    they overlap (floor is monotone, so this holds in floating point too): the candidate
    set is exactly the pairs whose boxes overlap, as in the x sweep."""
    out: list[Meet | None] = [None] * len(ns)
    todo = np.flatnonzero(ns >= 4)  # a triangle has no non-adjacent edges
    if not todo.size:
        return out
    if todo.size < len(ns):
        pts, ns = pts[np.repeat(ns >= 4, ns)], ns[todo]
    first = np.concatenate(([0], np.cumsum(ns)[:-1])).astype(np.intp)
    x, y = pts[:, 0], pts[:, 1]
    total_edges = len(x)
    pid = np.repeat(np.arange(len(ns)), ns)
    nxt = np.arange(1, total_edges + 1)
    nxt[first + ns - 1] = first  # each polygon's last edge closes it
    x2, y2 = x[nxt], y[nxt]
    xlo, xhi = np.minimum(x, x2), np.maximum(x, x2)
    ylo, yhi = np.minimum(y, y2), np.maximum(y, y2)
    ext = np.maximum(xhi - xlo, yhi - ylo)
    side_p = np.add.reduceat(ext, first) / ns
    gx, gy = np.minimum.reduceat(xlo, first), np.minimum.reduceat(ylo, first)
    side_p = np.where(side_p > 0, side_p, 1.0)
    side, ox, oy = side_p[pid], gx[pid], gy[pid]
    fx0, fx1 = np.floor((xlo - ox) / side), np.floor((xhi - ox) / side)
    fy0, fy1 = np.floor((ylo - oy) / side), np.floor((yhi - oy) / side)
    spans = (fx1 - fx0 + 1) * (fy1 - fy0 + 1)
    grid_cells = (np.maximum.reduceat(fx1, first) + 1) * (np.maximum.reduceat(fy1, first) + 1)
    crowded = (np.add.reduceat(spans, first) > _CELLS_PER_EDGE * ns) \
        | (grid_cells > 2.0 ** 40)
    if crowded.any():  # long edges: those polygons on their own, the rest together
        for k in np.flatnonzero(crowded).tolist():
            out[int(todo[k])] = segments_meet(pts[first[k]:first[k] + ns[k]])
        rest = np.flatnonzero(~crowded)
        for k, meet in zip(rest.tolist(), _meets_grid(pts[~crowded[pid]], ns[rest]),
                           strict=True):
            out[int(todo[k])] = meet
        return out
    cx0, cy0 = fx0.astype(np.int64), fy0.astype(np.int64)
    wx = (fx1 - fx0).astype(np.int64) + 1
    cells = spans.astype(np.int64)
    ncol_p = np.maximum.reduceat(fx1, first).astype(np.int64) + 1
    nrow_p = np.maximum.reduceat(fy1, first).astype(np.int64) + 1
    base_p = np.concatenate(([0], np.cumsum(ncol_p * nrow_p)[:-1]))
    ncol, base = ncol_p[pid], base_p[pid]
    n_entries = int(cells.sum())
    edge = np.repeat(np.arange(total_edges), cells)
    k = np.arange(n_entries) - np.repeat(np.cumsum(cells) - cells, cells)
    w = wx[edge]
    cell = base[edge] + (cy0[edge] + k // w) * ncol[edge] + cx0[edge] + k % w
    order = np.lexsort((edge, cell))
    cell, edge = cell[order], edge[order]
    p, q = _pairs_in_groups(cell)
    ei, ej, at = edge[p], edge[q], cell[p]
    gap = np.abs(ei - ej)
    keep = (gap > 1) & (gap != ns[pid[ei]] - 1) & (xlo[ei] <= xhi[ej]) \
        & (xlo[ej] <= xhi[ei]) & (ylo[ei] <= yhi[ej]) & (ylo[ej] <= yhi[ei])
    ei, ej, at = ei[keep], ej[keep], at[keep]
    kx = np.floor((np.maximum(xlo[ei], xlo[ej]) - ox[ei]) / side[ei]).astype(np.int64)
    ky = np.floor((np.maximum(ylo[ei], ylo[ej]) - oy[ei]) / side[ei]).astype(np.int64)
    once = at == base[ei] + ky * ncol[ei] + kx
    ei, ej = ei[once], ej[once]
    ei, ej = np.minimum(ei, ej), np.maximum(ei, ej)
    _first_meets(out, todo, first, pid, ei, ej, pts, pts[nxt])
    return out
