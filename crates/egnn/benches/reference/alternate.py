"""Alternating timing of the burn and PyTorch training steps on a loaded machine.

    python alternate.py PROFILE_BINARY [N] [ROUNDS] [STEPS]

Runs ROUNDS rounds; each round times STEPS PyTorch steps (egnn_step.py's model, one
thread, in this process) and then STEPS burn steps (`PROFILE_BINARY N STEPS`, the egnn
crate's profile example, RAYON_NUM_THREADS=1), alternating which side goes first. Other
jobs slow both sides alike when they alternate quickly, so the per-round ratios and the
medians and minima over all steps are comparable even when single runs are not.
"""
import os
import subprocess
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import egnn_step as ref  # noqa: E402


def main():
    binary = sys.argv[1]
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 1000
    rounds = int(sys.argv[3]) if len(sys.argv) > 3 else 6
    steps = int(sys.argv[4]) if len(sys.argv) > 4 else 8
    torch.set_num_threads(1)
    step, _ = ref.make_step(n)
    env = dict(os.environ, RAYON_NUM_THREADS="1")

    def torch_round():
        out = []
        for _ in range(steps):
            t0 = time.perf_counter()
            step()
            out.append(1e3 * (time.perf_counter() - t0))
        return out

    def burn_round():
        # One warm-up step inside the process, dropped.
        res = subprocess.run([binary, str(n), str(steps + 1)], env=env, capture_output=True, text=True, check=True)
        t = [float(line.split()[1]) for line in res.stdout.splitlines() if line.startswith("step_ms")]
        return t[1:]

    all_t, all_b, ratios = [], [], []
    for r in range(rounds):
        if r % 2 == 0:
            t = torch_round()
            bb = burn_round()
        else:
            bb = burn_round()
            t = torch_round()
        all_t += t
        all_b += bb
        ratios.append(np.median(bb) / np.median(t))
        print(f"round {r}: torch median {np.median(t):.1f} ms, burn median {np.median(bb):.1f} ms, "
              f"ratio {ratios[-1]:.2f}  (load {os.getloadavg()[0]:.1f})", flush=True)
    print(f"N = {n}: torch {torch.__version__} median {np.median(all_t):.1f} min {min(all_t):.1f} ms; "
          f"burn median {np.median(all_b):.1f} min {min(all_b):.1f} ms; "
          f"ratio of medians {np.median(all_b) / np.median(all_t):.2f}, of minima {min(all_b) / min(all_t):.2f}, "
          f"median of round ratios {np.median(ratios):.2f}")


if __name__ == "__main__":
    main()
