"""Writes distances.json: seeded random persistence diagrams with GUDHI's distances.

Points are (birth, death) with birth >= death, the topology crate's convention; GUDHI
expects birth <= death, so each point is passed to it swapped (an isometry of the plane
that fixes the diagonal). Values: gudhi.bottleneck_distance(a, b, e=0) and
gudhi.wasserstein.wasserstein_distance(a, b, order=p, internal_p=q) for
(p, q) in (1, inf), (2, 2), (2, inf), (1, 2).

    python3 -m venv /tmp/gvenv && /tmp/gvenv/bin/pip install gudhi pot
    /tmp/gvenv/bin/python crates/topology/tests/reference/distances.py
"""

import json
import os

import gudhi
import numpy as np
import ot
from gudhi.wasserstein import wasserstein_distance

SEED = 20261
CASES = 160


def draw(rng, n, kind):
    if kind == "grid":  # many ties, duplicates and diagonal points
        x = rng.integers(0, 9, size=(n, 2)) / 8.0
    elif kind == "decimal":
        x = np.round(rng.random((n, 2)), 3)
    else:  # full precision
        x = rng.random((n, 2))
    pts = np.sort(x, axis=1)[:, ::-1]  # birth >= death
    if n and kind != "grid":
        # duplicates, diagonal points, essential-like points (1, 0)
        for k in range(n):
            r = rng.random()
            if r < 0.08 and k > 0:
                pts[k] = pts[rng.integers(0, k)]
            elif r < 0.14:
                pts[k, 1] = pts[k, 0]
            elif r < 0.18:
                pts[k] = (1.0, 0.0)
    return pts


def near(rng, pts, kind):
    """A noisy copy of pts with a few points dropped or added."""
    q = pts + rng.normal(0, 0.03, size=pts.shape)
    if kind != "full":
        q = np.round(q, 3)
    q = np.clip(q, 0.0, 1.0)
    q = np.sort(q, axis=1)[:, ::-1]
    keep = rng.random(len(q)) > 0.15
    extra = draw(rng, int(rng.integers(0, 4)), kind)
    return np.vstack([q[keep], extra]).reshape(-1, 2)


def gudhi_values(a, b):
    ga, gb = a[:, ::-1].copy(), b[:, ::-1].copy()  # birth <= death for GUDHI
    return {
        "bottleneck": float(gudhi.bottleneck_distance(ga, gb, e=0)),
        "w1_inf": float(wasserstein_distance(ga, gb, order=1.0, internal_p=np.inf)),
        "w2_l2": float(wasserstein_distance(ga, gb, order=2.0, internal_p=2.0)),
        "w2_inf": float(wasserstein_distance(ga, gb, order=2.0, internal_p=np.inf)),
        "w1_l2": float(wasserstein_distance(ga, gb, order=1.0, internal_p=2.0)),
    }


def main():
    rng = np.random.default_rng(SEED)
    cases = []
    fixed = [(0, 0), (0, 5), (7, 0), (1, 1)]
    for c in range(CASES):
        kind = ["grid", "decimal", "decimal", "full"][c % 4]
        if c < len(fixed):
            na, nb = fixed[c]
            a, b = draw(rng, na, kind), draw(rng, nb, kind)
        else:
            a = draw(rng, int(rng.integers(0, 41)), kind)
            if rng.random() < 0.4:
                b = near(rng, a, kind)
            else:
                b = draw(rng, int(rng.integers(0, 41)), kind)
        a, b = a.reshape(-1, 2), b.reshape(-1, 2)
        case = {"kind": kind, "a": a.tolist(), "b": b.tolist()}
        case.update(gudhi_values(a, b))
        cases.append(case)
    out = {
        "generator": "crates/topology/tests/reference/distances.py",
        "seed": SEED,
        "gudhi": gudhi.__version__,
        "pot": ot.__version__,
        "convention": "points (birth, death), birth >= death; passed to GUDHI as (death, birth)",
        "cases": cases,
    }
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "distances.json")
    with open(path, "w") as f:
        json.dump(out, f, separators=(",", ":"))
        f.write("\n")
    print(f"{len(cases)} cases, {os.path.getsize(path)} bytes -> {path}")


if __name__ == "__main__":
    main()
