#!/usr/bin/env python3
"""Turns criterion's estimates of `cargo bench -p lbm --bench mlups` into the MLUPS table.

Usage: python3 mlups_table.py $CARGO_TARGET_DIR/criterion
Bound = memcpy bandwidth (bytes read + written) / bytes per node (27 values: 9 loads,
9 stores, 9 write-allocate reads).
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
print("| precision | N | threads | MLUPS | bound (27 values/node) | fraction |")
print("|---|---|---|---|---|---|")
for prec, size in (("f32", 4), ("f64", 8)):
    for n in (128, 512, 2048):
        for t in (1, 2):
            bound = bws[t] * 1e3 / (27 * size)  # MLUPS
            d = root / f"step_{prec}" / f"{t}t" / str(n)
            if not d.exists():
                continue
            mlups = n * n / median_ns(d) * 1e3
            print(f"| {prec} | {n}² | {t} | {mlups:.0f} | {bound:.0f} | {mlups / bound:.0%} |")
