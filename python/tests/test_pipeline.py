"""run() on data/scenes/tiny.toml, then load(): DataFrames with their provenance, the
persistence table equal to activeforce.persistence on the same force networks, and
EgnnModel on the run's checkpoint equal to the stage's predictions."""

import json

import numpy as np
import pytest

import activeforce as af

pd = pytest.importorskip("pandas")
pytest.importorskip("pyarrow")
tomllib = pytest.importorskip("tomllib")



@pytest.fixture(scope="module")
def tiny(root, tmp_path_factory):
    """The whole pipeline on the tiny scene (about a second)."""
    out = tmp_path_factory.mktemp("tiny")
    result = af.run(root / "data/scenes/tiny.toml", out=out)
    return out, result


def test_run_reports_each_stage(tiny):
    out, result = tiny
    assert result.out == out
    assert [s["stage"] for s in result.stages] == list(af.STAGES)
    assert all(s["status"] == "ran" and s["seconds"] >= 0 and s["summary"] for s in result.stages)
    for name in ("scene.toml", "components.txt", "pipeline.json", "report.html"):
        assert (out / name).is_file(), name


def test_some_stages(root, tmp_path):
    first = af.run(root / "data/scenes/tiny.toml", out=tmp_path, stages=["simulate", "graph"])
    assert [s["stage"] for s in first.stages] == ["simulate", "graph"]
    assert sorted(af.load(tmp_path)) == ["edges", "fields", "pairs", "particles"]
    # Stages run in pipeline order whatever the order given; a rerun skips what is done.
    again = af.run(root / "data/scenes/tiny.toml", out=tmp_path, stages=["topology", "graph"])
    assert [(s["stage"], s["status"]) for s in again.stages] == [("graph", "skipped"), ("topology", "ran")]
    assert not (tmp_path / "pipeline.json").exists()  # only a full run writes it


def test_rerun_skips_up_to_date_stages(root, tiny):
    out, _ = tiny
    again = af.run(root / "data/scenes/tiny.toml", out=out, stages=["graph", "topology"])
    assert [s["status"] for s in again.stages] == ["skipped", "skipped"]
    forced = af.run(root / "data/scenes/tiny.toml", out=out, stages="topology", force=True)
    assert [s["status"] for s in forced.stages] == ["ran"]


def test_load_returns_dataframes_with_provenance(tiny):
    out, _ = tiny
    tables = af.load(out)
    for name in ["particles", "pairs", "edges", "persistence", "descriptors", "node_metrics", "edge_metrics"]:
        assert name in tables, name
        df = tables[name]
        assert isinstance(df, pd.DataFrame) and len(df) > 0
        prov = df.attrs["provenance"]
        assert set(prov) == {"stage", "crate_version", "scene_hash", "seed", "inputs"}
        assert prov["seed"] == 7 and len(prov["scene_hash"]) > 0
    assert tables["particles"].attrs["provenance"]["stage"] == "simulate"
    assert tables["persistence"].attrs["provenance"]["stage"] == "topology"
    assert set(tables["persistence"].attrs["provenance"]["inputs"]) == {"pairs.parquet", "edges.parquet"}
    json.dumps(tables["edges"].attrs["provenance"])  # plain JSON types
    # Named tables only.
    some = af.load(out, tables=["edges"])
    assert list(some) == ["edges"]
    with pytest.raises(FileNotFoundError):
        af.load(out, tables=["no_such_table"])
    with pytest.raises(FileNotFoundError):
        af.load(out / "missing")


def step_graph(tables, step):
    """The step's graph as the topology stage builds it: edge ids = rows of the step in the
    edges table, raw weight = |f_ij| from pairs (0 without a row), min-max normalised."""
    e = tables["edges"]
    e = e[e.step == step].reset_index(drop=True)
    p = tables["pairs"]
    p = p[p.step == step]
    mag = dict(zip(zip(p.i, p.j), np.hypot(p.fx, p.fy)))
    raw = np.array([mag.get((a, b), 0.0) for a, b in zip(e.i, e.j)])
    return e.i.to_numpy(), e.j.to_numpy(), raw


def test_persistence_table_equals_the_function(root, tiny):
    out, _ = tiny
    tables = af.load(out)
    n = int(tables["particles"].groupby("step").size().iloc[0])
    pers = tables["persistence"]
    for step in sorted(pers.step.unique())[:3]:
        i, j, raw = step_graph(tables, step)
        w = (raw - raw.min()) / (raw.max() - raw.min())
        d = af.persistence(n, i, j, w)
        rows = pers[pers.step == step]
        for col in d._fields:
            assert np.array_equal(getattr(d, col), rows[col].to_numpy()), (step, col)
        value, grad = af.topo_loss(n, i, j, raw)
        assert np.isfinite(value) and grad.shape == raw.shape


def test_descriptors_table_equals_the_function(root, tiny):
    out, _ = tiny
    tables = af.load(out)
    desc = tables["descriptors"]
    names = [c for c in desc.columns if c not in ("run", "step")]
    scene_seed = desc.attrs["provenance"]["seed"]
    step = int(desc.step.iloc[0])
    part = tables["particles"]
    part = part[part.step == step].sort_values("id")
    n = len(part)
    i, j, raw = step_graph(tables, step)
    e = tables["edges"]
    e = e[e.step == step]
    positions = part[["x", "y"]].to_numpy()
    p = tables["pairs"]
    p = p[p.step == step]
    f = dict(zip(zip(p.i, p.j), zip(p.fx, p.fy)))
    forces = np.array([f.get((a, b), (0.0, 0.0)) for a, b in zip(i, j)])
    side = tomllib.loads((root / "data/scenes/tiny.toml").read_text())["box"]["side"]
    got = af.descriptors(n, i, j, raw, positions=positions, theta=part.theta.to_numpy(), box=side,
                         seed=scene_seed, forces=forces)  # fmt: skip
    assert list(got) == names
    row = desc.iloc[0]
    for name in names:
        a, b = float(got[name]), float(row[name]) if row[name] is not None else float("nan")
        assert (np.isnan(a) and np.isnan(b)) or np.isclose(a, b, rtol=1e-12, atol=1e-12), name


def test_egnn_model_reproduces_the_stage_predictions(root, tiny):
    """EgnnModel on the run's own checkpoint gives the pinn stage's `egnn` predictions (burn's
    forward pass there, the burn-free one here) for every pair of a step."""
    out, _ = tiny
    model = af.EgnnModel(out / "pinn" / "egnn")
    assert model.label == "egnn@tiny"
    tables = af.load(out)
    side = tomllib.loads((root / "data/scenes/tiny.toml").read_text())["box"]["side"]
    pred = tables["pair_predictions"]
    pred = pred[pred.run == "egnn"]
    for step in sorted(pred.step.unique())[-2:]:
        part = tables["particles"]
        part = part[part.step == step].sort_values("id")
        e = tables["edges"]
        e = e[e.step == step]
        i, j = e.i.to_numpy(), e.j.to_numpy()
        xy = part[["x", "y"]].to_numpy()
        d = xy[i] - xy[j]
        d -= side * np.round(d / side)
        got = model.forward(part.theta.to_numpy(), i, j, d[:, 0], d[:, 1])
        assert got["pair_force"].shape == (len(i), 2) and got["force"].shape == (len(part), 2)
        want = pred[pred.step == step].set_index(["i", "j"]).loc[list(zip(i, j)), ["fx", "fy"]].to_numpy()
        scale = np.abs(want).max()
        assert np.abs(got["pair_force"] - want).max() <= 1e-4 * scale, step
        assert np.allclose(got["force"], got["interaction"] + got["propulsion"])
    arrays = {k: v for k, v in model.weights().items() if isinstance(v, np.ndarray)}
    width = arrays["embedding"].shape[0]
    assert arrays["layers.0.receiver.weight"].shape == (width, width)
    assert arrays["layers.0.attributes.weight"].shape == (5, width)
    assert arrays["feature_mean"].shape == arrays["feature_std"].shape == (5,)
    assert all(np.isfinite(v).all() for v in arrays.values())
    assert all(v.dtype == np.float32 for k, v in arrays.items() if not k.startswith("feature_"))
