"""SciPy cKDTree reference: periodic `boxsize`, build + `query_pairs(r, output_type='ndarray')`,
at mean degree 28 (density 28/(pi r_c^2), r_c = 3), as the Rust bench `search`.

Run: /work/venv-graph/bin/python crates/graph/benches/reference/ckdtree.py [max_n]
Prints the median wall time and the mean CPU time (process_time) of build + query (one
thread: cKDTree builds and queries serially) and the pair count, per N.
"""
import sys
import time

import numpy as np
import scipy
from scipy.spatial import cKDTree

CUTOFF = 3.0
MEAN_DEGREE = 28.0


def main():
    max_n = int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000
    print(f"scipy {scipy.__version__}, numpy {np.__version__}")
    for n in [1_000, 10_000, 100_000, 1_000_000]:
        if n > max_n:
            break
        density = MEAN_DEGREE / (np.pi * CUTOFF**2)
        side = np.sqrt(n / density)
        rng = np.random.default_rng(7)
        pts = rng.random((n, 2)) * side
        reps = 3 if n >= 1_000_000 else 10 if n >= 100_000 else 30
        times, cpu = [], []
        for _ in range(reps):
            t0, c0 = time.perf_counter(), time.process_time()
            tree = cKDTree(pts, boxsize=side)
            pairs = tree.query_pairs(CUTOFF, output_type="ndarray")
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        print(
            f"N={n}: wall median {np.median(times) * 1e3:.3f} ms, CPU mean {np.mean(cpu) * 1e3:.3f} ms "
            f"over {reps}, {len(pairs)} pairs"
        )


if __name__ == "__main__":
    main()
