from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline

from ivos_bench.errors import IvosError
from ivos_bench.trajectory import fit_spline, read_waypoints, sample

HEADER = "time_s,a1,a2,a3,a4,a5,a6,a7"


def write(tmp_path: Path, rows: list[str], name: str = "waypoints.csv") -> Path:
    p = tmp_path / name
    p.write_text("\n".join([HEADER, *rows]) + "\n")
    return p


def row(t: float, v: float = 0.1) -> str:
    return f"{t}," + ",".join(str(v * (j + 1)) for j in range(7))


def test_reads_rows_and_skips_comments(tmp_path: Path) -> None:
    p = tmp_path / "w.csv"
    p.write_text(f"# kinesthetic teaching\n{HEADER}\n{row(0.0)}\n\n# pause\n{row(0.5, 0.2)}\n")
    wp = read_waypoints(p)
    assert wp.t.tolist() == [0.0, 0.5]
    assert wp.q.shape == (2, 7)
    assert wp.q[1, 6] == pytest.approx(1.4)
    assert wp.lines == (3, 6)
    assert wp.joint_names == tuple(f"a{i}" for i in range(1, 8))


@pytest.mark.parametrize(("rows", "line", "what"), [
    ([row(0.0), row(0.5), row(0.5)], 4, "duplicate time stamp"),
    ([row(0.0), row(0.5), row(0.2)], 4, "backwards"),
    ([row(0.0), "0.5,1,2,nan,4,5,6,7"], 3, "not finite"),
    ([row(0.0), "inf,1,2,3,4,5,6,7"], 3, "not finite"),
    ([row(0.0), "0.5,1,2,x,4,5,6,7"], 3, "not a number"),
    ([row(0.0), "0.5,1,2,3,4,5,6"], 3, "expected 8 values"),
    ([row(0.0)], None, "at least 2"),
])
def test_invalid_files_are_located(tmp_path: Path, rows: list[str], line: int | None,
                                   what: str) -> None:
    p = write(tmp_path, rows)
    with pytest.raises(IvosError, match=what) as err:
        read_waypoints(p)
    assert err.value.location is not None and err.value.location.file == str(p)
    assert err.value.location.line == line


def test_wrong_header_and_joint_limits(tmp_path: Path) -> None:
    p = tmp_path / "w.csv"
    p.write_text("time_s,a1,a2\n0,1,2\n")
    with pytest.raises(IvosError, match="header"):
        read_waypoints(p)
    p = write(tmp_path, [row(0.0), row(1.0, 0.5)])  # a7 = 3.5 on line 3
    with pytest.raises(IvosError, match=r"a7 = 3\.5 rad is outside") as err:
        read_waypoints(p, [[-3.0, 3.0]] * 7)
    assert err.value.location is not None
    assert (err.value.location.line, err.value.location.column) == (3, 8)
    assert read_waypoints(p, [[-4.0, 4.0]] * 7).q.shape == (2, 7)


def _spline_from(t: np.ndarray, q: np.ndarray, tmp_path: Path):  # type: ignore[no-untyped-def]
    p = tmp_path / "w.csv"
    p.write_text("\n".join([HEADER] + [",".join(repr(float(v)) for v in (ti, *qi))
                                       for ti, qi in zip(t, q, strict=True)]) + "\n")
    return fit_spline(read_waypoints(p))


def test_matches_scipy_clamped_spline_and_clamps_outside(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    t = np.array([0.0, 0.4, 0.9, 1.3, 2.0])
    q = rng.uniform(-1, 1, (5, 7))
    js = _spline_from(t, q, tmp_path)
    times = np.array([-0.5, 0.0, 0.13, 0.9, 1.77, 2.0, 3.0])
    pos, vel, acc = sample(js, times)
    for j in range(7):
        ref = CubicSpline(t, q[:, j], bc_type="clamped")
        inside = (times >= 0) & (times <= 2)
        np.testing.assert_allclose(pos[inside, j], ref(times[inside]), atol=1e-12)
        np.testing.assert_allclose(vel[inside, j], ref(times[inside], 1), atol=1e-12)
        np.testing.assert_allclose(acc[inside, j], ref(times[inside], 2), atol=1e-12)
    np.testing.assert_allclose(pos[0], q[0])
    np.testing.assert_allclose(pos[-1], q[-1])
    assert not vel[[0, -1]].any() and not acc[[0, -1]].any()


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(0.05, 2.0), min_size=1, max_size=8),
       st.integers(0, 2**31 - 1))
def test_c2_continuity_and_zero_end_velocity(gaps: list[float], seed: int) -> None:
    t = np.concatenate([[0.0], np.cumsum(gaps)])
    q = np.random.default_rng(seed).uniform(-2, 2, (len(t), 7))
    from ivos_bench.trajectory.waypoints import Waypoints

    js = fit_spline(Waypoints(t=t, q=q, joint_names=tuple(f"a{i}" for i in range(1, 8)),
                              lines=tuple(range(len(t)))))
    pos, vel, _ = sample(js, t)
    np.testing.assert_allclose(pos, q, atol=1e-9)
    np.testing.assert_allclose(vel[[0, -1]], 0.0, atol=1e-9)
    eps = 1e-7
    for knot in t[1:-1]:
        left = [js.spline(knot - eps, d) for d in range(3)]
        right = [js.spline(knot + eps, d) for d in range(3)]
        for d in range(3):
            scale = 1 + np.abs(left[d]).max()
            np.testing.assert_allclose(left[d], right[d], atol=1e-4 * scale)


finite = st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(0.001, 5.0), st.lists(finite, min_size=7, max_size=7)),
                min_size=2, max_size=12),
       st.data())
def test_waypoint_parser_round_trip_and_located_duplicates(
        rows: list[tuple[float, list[float]]], data: st.DataObject) -> None:
    import tempfile

    t = np.cumsum([g for g, _ in rows])
    q = np.array([r for _, r in rows])
    lines = [HEADER] + [",".join(repr(float(v)) for v in (ti, *qi))
                        for ti, qi in zip(t, q, strict=True)]
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "w.csv"
        p.write_text("\n".join(lines) + "\n")
        wp = read_waypoints(p, [[-3.0, 3.0]] * 7)
        np.testing.assert_array_equal(wp.t, t)
        np.testing.assert_array_equal(wp.q, q)
        k = data.draw(st.integers(1, len(rows) - 1))  # row k repeats row k-1's stamp
        bad = list(lines)
        bad[k + 1] = ",".join([repr(float(t[k - 1])), *bad[k + 1].split(",")[1:]])
        p.write_text("\n".join(bad) + "\n")
        with pytest.raises(IvosError, match="duplicate time stamp") as err:
            read_waypoints(p)
        assert err.value.location is not None and err.value.location.line == k + 2
