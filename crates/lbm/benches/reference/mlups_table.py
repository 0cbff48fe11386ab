#!/usr/bin/env python3
"""Turns criterion's estimates of `cargo bench -p lbm --bench mlups` into the MLUPS table.

Usage: python3 mlups_table.py $CARGO_TARGET_DIR/criterion
Bound = memcpy bandwidth (bytes read + written) / bytes per node: 18 values for the
in-place (AA) kernel, 27 for the two-lattice kernel (9 loads, 9 stores, 9 write-allocate
reads). One benchmark iteration is two steps.
"""
import json
import pathlib
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/criterion")


def median_ns(path):
    return json.loads((path / "new" / "estimates.json").read_text())["median"]["point_estimate"]


bws = {t: 2 * (256 << 20) / median_ns(root / "memcpy" / name) for t, name in ((1, "256MiB"), (2, "256MiB_2t"))}
for t, bw in bws.items():
    print(f"memcpy 256 MiB, {t} thread(s): {bw:.1f} GB/s (read + write)")
print("| precision | N | threads | MLUPS in place | MLUPS two lattices | ratio | in place / 18-value bound | two lattices / 27-value bound |")
print("|---|---|---|---|---|---|---|---|")
for prec, size in (("f32", 4), ("f64", 8)):
    for n in (128, 512, 2048):
        for t in (1, 2):
            rates = {}
            for scheme in ("aa", "two"):
                d = root / f"step_{prec}" / f"{scheme}_{t}t" / str(n)
                if d.exists():
                    rates[scheme] = 2 * n * n / median_ns(d) * 1e3
            if len(rates) < 2:
                continue
            aa, two = rates["aa"], rates["two"]
            b18, b27 = bws[t] * 1e3 / (18 * size), bws[t] * 1e3 / (27 * size)  # MLUPS
            print(f"| {prec} | {n}² | {t} | {aa:.0f} | {two:.0f} | {aa / two:.2f} | {aa / b18:.0%} | {two / b27:.0%} |")
