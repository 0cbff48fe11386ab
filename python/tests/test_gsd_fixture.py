"""The committed GSD fixture, read with the `gsd` package, equals its expected poses.

``data/fixtures/small.gsd`` and ``small_gsd.csv`` come from ``data/fixtures/make_gsd.py``;
the Rust reader is checked against the same CSV (``crates/shared/tests/import_gsd.rs``).
Here the reference package reads the file again, so a changed fixture or a changed
``gsd`` reading of it is caught.
"""

import csv
import math
from pathlib import Path

import pytest

gsd = pytest.importorskip("gsd")
import gsd.fl  # noqa: E402
import gsd.hoomd  # noqa: E402

FIXTURES = Path(__file__).resolve().parents[2] / "data" / "fixtures"


def expected():
    with open(FIXTURES / "small_gsd.csv", newline="") as f:
        return [
            (int(r["step"]), int(r["id"]), float(r["x"]), float(r["y"]), float(r["theta"]))
            for r in csv.DictReader(f)
        ]


def read_back():
    rows = []
    with gsd.hoomd.open(FIXTURES / "small.gsd", "r") as traj:
        for frame in traj:
            assert frame.configuration.dimensions == 2
            lx, ly, _, xy, xz, yz = (float(v) for v in frame.configuration.box)
            assert lx == ly == 10.0 and xy == xz == yz == 0.0
            for i in range(frame.particles.N):
                x, y, z = (float(v) for v in frame.particles.position[i])
                assert z == 0.0
                xy_box = []
                for v in (x, y):
                    w = (v + lx / 2) % lx
                    xy_box.append(0.0 if w >= lx else w)
                qw, _, _, qz = (float(c) for c in frame.particles.orientation[i])
                rows.append((int(frame.configuration.step), i, *xy_box, 2 * math.atan2(qz, qw)))
    return rows


def test_gsd_reads_the_fixture_as_the_csv_says():
    got, want = read_back(), expected()
    assert len(got) == len(want) == 60
    for g, w in zip(got, want):
        assert g[:4] == w[:4]
        # theta is atan2 of this platform's libm; the CSV's may come from another.
        assert g[4] == pytest.approx(w[4], rel=1e-15, abs=1e-15)


def test_frame_one_takes_frame_zero_orientations():
    with gsd.fl.open(FIXTURES / "small.gsd", "r") as f:
        assert f.nframes == 3
        assert f.chunk_exists(0, "particles/orientation")
        assert not f.chunk_exists(1, "particles/orientation")
        assert f.chunk_exists(2, "particles/orientation")
    rows = read_back()
    assert [r[4] for r in rows[20:40]] == [r[4] for r in rows[:20]]
