"""Bad arrays raise ValueError with the command-line tools' one-line messages; nothing crashes.

Layouts the crates do not take directly (other integer dtypes, float32, strided views) are
converted and give the same results as the plain arrays.
"""

import threading
import time

import numpy as np
import pytest

import activeforce as af

I = np.array([0, 1, 2, 3], dtype=np.uint32)
J = np.array([1, 2, 3, 0], dtype=np.uint32)
W = np.array([0.9, 0.8, 0.7, 0.6])


def raises(message, f, *args, **kwargs):
    """Asserts that f(*args, **kwargs) raises ValueError with exactly `message`."""
    with pytest.raises(ValueError) as e:
        f(*args, **kwargs)
    assert str(e.value) == message
    return e


@pytest.mark.parametrize("f", [af.persistence, af.topo_loss, af.descriptors])
def test_wrong_lengths(f):
    raises("edge columns differ in length: i has 4, j has 3, w has 4", f, 4, I, J[:3], W)
    raises("edge columns differ in length: i has 4, j has 4, w has 5", f, 4, I, J, np.append(W, 0.5))


def test_nan_and_out_of_range_weights():
    w = W.copy()
    w[1] = np.nan
    raises("edge 1: weight NaN is not finite", af.persistence, 4, I, J, w)
    raises("edge 1: weight NaN is not finite", af.topo_loss, 4, I, J, w)
    raises("edge 1 (1, 2): weight = NaN must be finite and >= 0", af.descriptors, 4, I, J, w)
    w[1] = np.inf
    raises("edge 1: weight inf is not finite", af.persistence, 4, I, J, w)
    raises("edge 0: weight 1.5 is outside the filtration range [0, 1]", af.persistence, 4, I, J, W + [0.6, 0, 0, 0])
    raises("edge 2: weight -1 is negative (raw weights are magnitudes)", af.topo_loss, 4, I, J, W - [0, 0, 1.7, 0])


def test_ids_at_or_above_n():
    raises("edge 3: node 4 is outside 0..4", af.persistence, 4, I, np.array([1, 2, 3, 4]), W)
    raises("edge 0: node 9 is outside 0..3", af.topo_loss, 3, np.array([9, 1, 2, 0]), J, W)
    raises("edge 2 (2, 3): node id 3 out of range 0..3", af.descriptors, 3, I, J, W)
    raises("the graph has no nodes (node count 0)", af.persistence, 0, I[:0], J[:0], W[:0])


def test_graph_errors():
    raises("edge 1: self-loop at node 1", af.persistence, 4, [0, 1], [1, 1], np.array([0.5, 0.5]))
    raises("edge 1: duplicate of edge 0 (nodes 0, 1)", af.persistence, 4, [0, 1], [1, 0], np.array([0.5, 0.5]))
    raises("edge 1 (0, 1) repeats edge 0", af.descriptors, 4, [0, 1], [1, 0], np.array([0.5, 0.5]))


def test_negative_and_huge_ids():
    raises("i[1] = -1: a node id must be an integer in 0..4294967295", af.persistence, 4, [0, -1], [1, 2], np.array([0.5, 0.5]))
    big = np.array([0, 1 << 40], dtype=np.int64)
    raises("j[1] = 1099511627776: a node id must be an integer in 0..4294967295", af.persistence, 4, [0, 1], big, np.array([0.5, 0.5]))
    raises("n = -3: must be >= 0", af.persistence, -3, I, J, W)
    raises("n: expected a non-negative integer, got 2.5", af.persistence, 2.5, I, J, W)


def test_wrong_dtypes():
    raises("i: dtype float64 is not an integer dtype; pass node ids as int32, int64 or uint32",
           af.persistence, 4, I.astype(float), J, W)  # fmt: skip
    raises("j: dtype bool is not an integer dtype; pass node ids as int32, int64 or uint32",
           af.descriptors, 4, I, J.astype(bool), W)  # fmt: skip
    raises("w: dtype int64 is not a floating-point dtype; pass float64 (or float32) values",
           af.topo_loss, 4, I, J, np.array([3, 2, 1, 1]))  # fmt: skip
    raises("w: dtype object is not a floating-point dtype; pass float64 (or float32) values",
           af.persistence, 4, I, J, np.array([0.1, "a", None, 0.2], dtype=object))  # fmt: skip
    raises("i: expected a 1-D array, got one with 2 dimension(s) (shape [2, 2])",
           af.persistence, 4, I.reshape(2, 2), J, W)  # fmt: skip
    raises("w: expected a numpy array, got str", af.persistence, 4, I, J, "0.5")
    raises("positions: expected shape (N, 2), got [5, 3]", af.neighbours, np.zeros((5, 3)), 10.0, 2.0)
    raises("positions: dtype int64 is not a floating-point dtype; pass float64 (or float32) values",
           af.neighbours, np.zeros((5, 2), dtype=np.int64), 10.0, 2.0)  # fmt: skip


def test_other_layouts_are_converted():
    ref = af.persistence(4, I, J, W)
    cases = [
        (I.astype(np.int64), J.astype(np.int32), W),
        (I.astype(np.uint64), J.astype(np.int16), W),
        (np.repeat(I, 2)[::2], np.repeat(J, 3)[::3], np.repeat(W, 2)[::2]),  # strided views
        (I[::-1][::-1], J, np.ascontiguousarray(W[::-1])[::-1]),  # negative strides
        (list(I), tuple(J), list(W)),
    ]
    for i, j, w in cases:
        got = af.persistence(4, i, j, w)
        for a, b in zip(got, ref):
            assert np.array_equal(a, b)
    assert not np.repeat(W, 2)[::2].flags.c_contiguous
    # float32 weights are widened exactly.
    w32 = W.astype(np.float32)
    got, ref = af.persistence(4, I, J, w32), af.persistence(4, I, J, w32.astype(np.float64))
    assert all(np.array_equal(a, b) for a, b in zip(got, ref))


def test_neighbour_errors():
    pos = np.random.default_rng(0).uniform(0, 10, (20, 2))
    raises("cutoff 5 >= half the box side 5: the minimum image is ambiguous", af.neighbours, pos, 10.0, 5.0)
    raises("cutoff -1: must be finite and > 0", af.neighbours, pos, 10.0, -1.0)
    raises("box side 0: must be finite and > 0", af.neighbours, pos, 0.0, 1.0)
    bad = pos.copy()
    bad[3, 1] = np.nan
    raises("position y of particle 3 is NaN, which is not finite", af.neighbours, bad, 10.0, 2.0)
    raises("box: only square periodic boxes are supported, got (10.0, 12.0)", af.neighbours, pos, (10.0, 12.0), 2.0)


def test_descriptor_argument_errors():
    raises("positions has 3 rows, expected n = 4", af.descriptors, 4, I, J, W, positions=np.zeros((3, 2)))
    raises("theta has 3 entries, expected 4", af.descriptors, 4, I, J, W, positions=np.zeros((4, 2)) + [[0, 0], [1, 0], [1, 1], [0, 1]], theta=np.zeros(3))
    raises("theta: the force alignment needs the pair forces: pass forces, or positions for central forces",
           af.descriptors, 4, I, J, W, theta=np.zeros(4))  # fmt: skip
    raises("box: the box only matters with positions (for the edge lengths)", af.descriptors, 4, I, J, W, box=10.0)


def test_loss_argument_errors():
    raises("`epsilon` = 1: must be in [0, 1)", af.topo_loss, 4, I, J, W, eps=1.0)
    raises("`beta0` = -1: must be >= 0", af.topo_loss, 4, I, J, W, beta=(-1, 0))
    raises("target has 3 weights, w has 4", af.match_loss, 4, I, J, W, W[:3])


def test_run_argument_errors(tmp_path):
    with pytest.raises(ValueError, match="unknown stage `simulat`; the stages are simulate, graph, pinn, topology, analysis"):
        af.run(out=tmp_path, stages=["simulat"])
    with pytest.raises(ValueError, match="nonexistent.toml"):
        af.run(scene=tmp_path / "nonexistent.toml", out=tmp_path)
    with pytest.raises(RuntimeError, match="stage `topology` needs .*pairs.parquet, which no earlier stage wrote"):
        af.run(scene=None, out=tmp_path / "empty", stages=["topology"])


def test_threads_run_in_parallel_and_agree():
    """The GIL is released during the computation: a Python thread keeps counting while
    one call runs, and calls from a thread pool give the single-threaded results."""
    g = af.random_geometric_graph(20000, 28.0, "uniform", seed=1)
    ref = af.persistence(g.n, g.i, g.j, g.w)
    ticks = [0]
    stop = threading.Event()

    def count():
        """Counts as fast as the GIL lets it."""
        while not stop.is_set():
            ticks[0] += 1

    t = threading.Thread(target=count)
    t.start()
    try:
        # The counter's rate while this thread sleeps, then while it computes.
        before = ticks[0]
        time.sleep(0.2)
        rate = (ticks[0] - before) / 0.2
        before = ticks[0]
        started = time.perf_counter()
        calls = 0
        while time.perf_counter() - started < 0.5 or calls < 2:
            af.persistence(g.n, g.i, g.j, g.w)
            calls += 1
        elapsed = time.perf_counter() - started
        during = ticks[0] - before
    finally:
        stop.set()
        t.join()
    # With the GIL held the counter could only move in the switch intervals (5 ms)
    # between calls; released, it keeps running during each call.
    share = during / (rate * elapsed)
    assert share > 0.25, (share, calls, elapsed)

    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(lambda _: af.persistence(g.n, g.i, g.j, g.w), range(4)))
    for r in results:
        assert all(np.array_equal(a, b) for a, b in zip(r, ref))


def test_scalar_arguments():
    # numpy integers are node counts too; negative seeds and counts are ValueErrors.
    assert len(af.persistence(np.int64(4), I, J, W).dim) == 5
    raises("seed = -1: must be >= 0", af.descriptors, 4, I, J, W, seed=-1)
    raises("analysis setting `louvain_seeds` = 0: must be >= 1", af.descriptors, 4, I, J, W, louvain_seeds=0)
    raises("seed = -2: must be >= 0", af.random_geometric_graph, 10, seed=-2)
    raises('weights = "flat": must be "smooth" or "uniform"', af.random_geometric_graph, 10, weights="flat")
    raises("beta: expected (beta0, beta1), got (1,)", af.topo_loss, 4, I, J, W, beta=(1,))
