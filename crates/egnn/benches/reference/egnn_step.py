"""PyTorch reference of the egnn crate's model and training step (not part of the tests).

Same architecture as crates/egnn/src/model.rs (per-node W_r h / W_s h gathered per edge,
ReLU messages, index_add_ aggregation divided by the mean degree, residual node update,
symmetrised pair scalar along n, propulsion along e), same loss (MSE on pair and particle
forces), global gradient-norm clipping and AdamW. Inputs are random graphs at number
density 28/(pi r_c^2), r_c = 3, like benches/step.rs.

    python egnn_step.py            # one CPU thread, N = 100, 1000, 10000, width 64
"""
import math
import sys
import time

import numpy as np
import torch

torch.set_num_threads(1)
torch.manual_seed(1)
W = 64
LAYERS = 3
F = 5


class Layer(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.receiver = torch.nn.Linear(W, W)
        self.sender = torch.nn.Linear(W, W, bias=False)
        self.attributes = torch.nn.Linear(F, W, bias=False)
        self.message = torch.nn.Linear(W, W)
        self.node_self = torch.nn.Linear(W, W)
        self.node_aggregate = torch.nn.Linear(W, W, bias=False)
        self.node_out = torch.nn.Linear(W, W)

    def forward(self, h, recv, send, attr, inv_degree):
        m = torch.relu(self.receiver(h)[recv] + self.sender(h)[send] + self.attributes(attr))
        m = torch.relu(self.message(m))
        agg = torch.zeros_like(h).index_add_(0, recv, m) * inv_degree
        u = torch.relu(self.node_self(h) + self.node_aggregate(agg))
        return h + self.node_out(u), m


class Egnn(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.embedding = torch.nn.Parameter(torch.randn(1, W))
        self.layers = torch.nn.ModuleList([Layer() for _ in range(LAYERS)])
        self.force_hidden = torch.nn.Linear(W, W)
        self.force_out = torch.nn.Linear(W, 1)
        self.propulsion = torch.nn.Linear(W, 1)

    def forward(self, n, recv, send, attr, unit, orient, inv_degree):
        h = self.embedding.expand(n, W)
        m = None
        for layer in self.layers:
            h, m = layer(h, recv, send, attr, inv_degree)
        phi = self.force_out(torch.relu(self.force_hidden(m)))
        p = phi.shape[0] // 2
        mag = 0.5 * (phi[:p] + phi[p:])
        edge_force = unit * torch.cat([mag, mag], 0)
        inter = torch.zeros(n, 2).index_add_(0, recv, edge_force)
        return edge_force[:p], inter + orient * self.propulsion(h)


def graph(n, rng):
    density = 28.0 / (math.pi * 9.0)
    side = math.sqrt(n / density)
    pos = rng.uniform(0, side, size=(n, 2))
    theta = rng.uniform(-math.pi, math.pi, size=n)
    ii, jj, dd = [], [], []
    for i in range(n):
        d = pos[i] - pos[i + 1:]
        d -= side * np.round(d / side)
        r2 = (d ** 2).sum(1)
        k = np.nonzero(r2 < 9.0)[0]
        ii.append(np.full(len(k), i))
        jj.append(k + i + 1)
        dd.append(d[k])
    i = np.concatenate(ii)
    j = np.concatenate(jj)
    d = np.concatenate(dd)
    return pos, theta, i, j, d


def batch(n, seed):
    rng = np.random.default_rng(seed)
    _, theta, i, j, d = graph(n, rng)
    recv = np.concatenate([i, j])
    send = np.concatenate([j, i])
    dd = np.concatenate([d, -d])
    r2 = (dd ** 2).sum(1)
    unit = dd / np.sqrt(r2)[:, None]
    e = np.stack([np.cos(theta), np.sin(theta)], 1)
    cr = (e[recv] * unit).sum(1)
    cs = (e[send] * unit).sum(1)
    ee = (e[recv] * e[send]).sum(1)
    attr = np.stack([r2, 1 / r2, cr, cs, ee], 1)
    attr = (attr - attr.mean(0)) / attr.std(0)
    t = lambda a, dt=torch.float32: torch.tensor(a, dtype=dt)
    p = len(i)
    return dict(
        n=n,
        recv=t(recv, torch.int64),
        send=t(send, torch.int64),
        attr=t(attr),
        unit=t(unit),
        orient=t(e),
        inv_degree=n / (2 * p),
        pair_target=torch.randn(p, 2),
        force_target=torch.randn(n, 2),
    )


def make_step(n):
    """One training step (forward, MSE loss, backward, clip, AdamW) at N = n, warmed up,
    and its batch."""
    b = batch(n, 7)
    model = Egnn()
    opt = torch.optim.AdamW(model.parameters(), lr=1e-3, weight_decay=1e-4)

    def step():
        pair, force = model(b["n"], b["recv"], b["send"], b["attr"], b["unit"], b["orient"], b["inv_degree"])
        loss = ((pair - b["pair_target"]) ** 2).mean() + ((force - b["force_target"]) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()

    for _ in range(3):
        step()
    return step, b


def main():
    sizes = [int(a) for a in sys.argv[1:]] or [100, 1000, 10000]
    for n in sizes:
        step, b = make_step(n)
        reps = max(5, int(2000 / n))
        times = []
        for _ in range(reps):
            t0 = time.perf_counter()
            step()
            times.append(time.perf_counter() - t0)
        print(f"torch {torch.__version__} N = {n}: {b['recv'].shape[0]} directed edges, "
              f"train step median {1e3 * np.median(times):.2f} ms over {reps}")


if __name__ == "__main__":
    main()
