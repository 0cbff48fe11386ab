# %% [markdown]
# # activeforce quickstart
#
# Simulate the paper scene (100 active particles in a lattice-Boltzmann fluid, 4,000
# steps), load its tables, compute the persistence diagram of the force network at step
# 4,000 and plot it. Run from the repository root after `pip install ./python`:
#
#     python python/examples/quickstart.py [--scene data/scenes/paper.toml] [--out out/quickstart]
#
# Each `# %%` cell also runs on its own in Jupyter or VS Code.

# %%
import argparse
import time

import numpy as np

import activeforce as af

parser = argparse.ArgumentParser()
parser.add_argument("--scene", default="data/scenes/paper.toml")
parser.add_argument("--out", default="out/quickstart")
parser.add_argument("--step", type=int, default=4000, help="the snapshot to analyse (the last one if absent)")
args, _ = parser.parse_known_args()

# %% Simulate and build the interaction graphs (the `simulate` and `graph` stages).
started = time.perf_counter()
result = af.run(args.scene, out=args.out, stages=["simulate", "graph"])
for s in result.stages:
    print(f"{s['stage']:<10} {s['status']:<8} {s['seconds']:7.1f} s  {s['summary']}")
print(f"stages: {time.perf_counter() - started:.1f} s")

# %% Load the tables as pandas DataFrames; the provenance rides along in df.attrs.
tables = af.load(result.out)
particles, pairs, edges = tables["particles"], tables["pairs"], tables["edges"]
print({name: len(df) for name, df in tables.items()})
print("particles written by", particles.attrs["provenance"]["stage"], "seed", particles.attrs["provenance"]["seed"])

# %% The force network of one step: edges within the cutoff, weight = |f_ij| from the pair
# forces, min-max normalised (as the `topology` stage does).
steps = np.sort(edges.step.unique())
step = args.step if args.step in steps else int(steps[-1])
e = edges[edges.step == step]
p = pairs[pairs.step == step]
magnitude = dict(zip(zip(p.i, p.j), np.hypot(p.fx, p.fy)))
raw = np.array([magnitude.get(key, 0.0) for key in zip(e.i, e.j)])
w = (raw - raw.min()) / (raw.max() - raw.min())
n = int((particles.step == step).sum())
i, j = e.i.to_numpy(), e.j.to_numpy()  # uint32: passed to Rust without a copy

# %% Persistence of the superlevel filtration, and the topological loss with its gradient.
d = af.persistence(n, i, j, w)
h0, h1 = d.dim == 0, d.dim == 1
print(f"step {step}: {n} nodes, {len(w)} edges; {h0.sum()} H0 bars, {h1.sum()} H1 bars "
      f"({(h1 & d.essential).sum()} essential)")
value, grad = af.topo_loss(n, i, j, raw)
print(f"L_topo = {value:.4f}; |dL/dw| max {np.abs(grad).max():.3g}")
desc = af.descriptors(n, i, j, raw, positions=particles[particles.step == step][["x", "y"]].to_numpy(), box=10.0)
print({k: round(desc[k], 4) for k in ("mean_degree", "avg_clustering", "spectral_gap", "avg_shortest_path")})

# %% Plot the diagram (birth on x, death on y; essential bars at death 0) if matplotlib is there.
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed: no plot")
else:
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    for k, colour in ((0, "tab:blue"), (1, "tab:orange")):
        sel = d.dim == k
        ax.scatter(d.birth[sel & ~d.essential], d.death[sel & ~d.essential], s=14, c=colour, label=f"H{k}")
        ax.scatter(d.birth[sel & d.essential], d.death[sel & d.essential], s=40, c=colour, marker="^",
                   label=f"H{k} essential")  # fmt: skip
    ax.plot([0, 1], [0, 1], "k--", lw=0.8)
    ax.set(xlim=(0, 1.02), ylim=(-0.02, 1.02), xlabel="birth (normalised |f|)", ylabel="death",
           title=f"force network, step {step}")  # fmt: skip
    ax.legend(loc="upper left", fontsize=8)
    path = f"{result.out}/persistence_step{step}.png"
    fig.savefig(path, dpi=120, bbox_inches="tight")
    print("diagram:", path)
