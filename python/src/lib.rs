//! `activeforce._native`: the Rust half of the `activeforce` Python package.
//!
//! Each function takes numpy arrays (borrowed without a copy when they already have the
//! dtype and layout the crates use: `uint32` ids, `float64` values, C-contiguous; see
//! [`arrays`]), releases the GIL for the computation, and returns new numpy arrays that
//! own the Rust vectors (no copy). Errors from the crates become `ValueError` with the
//! crate error's one-line message, the one the command-line tools print. The Python
//! wrappers in `activeforce/__init__.py` document the functions and shape the results.

mod arrays;
mod model;
mod run;

use std::cell::RefCell;

use analysis::{AnalysisConfig, Graph, NodeData, analyse};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use topology::{GraphRef, LossConfig, PersistenceOptions};

use arrays::{Column, count, floats, ids, points, value_error};

thread_local! {
    /// The persistence buffers, kept between calls of one thread (a training loop calls
    /// with graphs of one size: after the first call nothing is allocated, no fresh page
    /// is touched). Calls run with the GIL released, each on its caller's thread, so
    /// every thread has its own.
    static PERSISTENCE: RefCell<topology::Workspace> = RefCell::new(topology::Workspace::new());
    /// The same for the normalised loss.
    static LOSS: RefCell<topology::LossWorkspace> = RefCell::new(topology::LossWorkspace::default());
}

/// Runs `f` with this thread's persistence workspace (a fresh one if it is in use, which
/// nothing here does: the computations call no Python code).
fn with_persistence<T>(f: impl FnOnce(&mut topology::Workspace) -> T) -> T {
    PERSISTENCE.with(|ws| match ws.try_borrow_mut() {
        Ok(mut ws) => f(&mut ws),
        Err(_) => f(&mut topology::Workspace::new()),
    })
}

/// Runs `f` with this thread's loss workspace.
fn with_loss<T>(f: impl FnOnce(&mut topology::LossWorkspace) -> T) -> T {
    LOSS.with(|ws| match ws.try_borrow_mut() {
        Ok(mut ws) => f(&mut ws),
        Err(_) => f(&mut topology::LossWorkspace::default()),
    })
}

/// The six columns of a diagram: dim, birth, death, essential, birth_edge, death_edge.
type DiagramArrays<'py> = (
    Bound<'py, PyArray1<u32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<i64>>,
);

/// The edge columns i, j, w after conversion, checked to have one length (with the
/// topology crate's message).
struct Edges<'py> {
    i: Column<'py, u32>,
    j: Column<'py, u32>,
    w: Column<'py, f64>,
}

impl<'py> Edges<'py> {
    fn new(i: &Bound<'py, PyAny>, j: &Bound<'py, PyAny>, w: &Bound<'py, PyAny>) -> PyResult<Self> {
        let e = Edges { i: ids(i, "i")?, j: ids(j, "j")?, w: floats(w, "w")? };
        let (li, lj, lw) = (e.i.len(), e.j.len(), e.w.len());
        if li != lw || lj != lw {
            return Err(value_error(topology::Error::LengthMismatch { i: li, j: lj, w: lw }));
        }
        Ok(e)
    }

    fn graph(&self, nodes: usize) -> GraphRef<'_> {
        GraphRef::new(nodes, self.i.as_slice(), self.j.as_slice(), self.w.as_slice())
    }
}

/// A diagram as the `persistence` table's columns (−1 for a missing birth or death edge).
fn diagram_arrays<'py>(py: Python<'py>, d: &topology::Diagram) -> DiagramArrays<'py> {
    let b = &d.bars;
    (
        PyArray1::from_vec(py, b.iter().map(|x| x.dim).collect()),
        PyArray1::from_vec(py, b.iter().map(|x| x.birth).collect()),
        PyArray1::from_vec(py, b.iter().map(|x| x.death).collect()),
        PyArray1::from_vec(py, b.iter().map(|x| x.essential).collect()),
        PyArray1::from_vec(py, b.iter().map(|x| x.birth_edge.map_or(-1, i64::from)).collect()),
        PyArray1::from_vec(py, b.iter().map(|x| x.death_edge.map_or(-1, i64::from)).collect()),
    )
}

/// Persistence diagram (dims 0 and 1) of the flag complex of a weighted graph, superlevel
/// filtration; weights in [0, 1].
#[pyfunction]
#[pyo3(signature = (n, i, j, w, keep_zero_length = false))]
fn persistence<'py>(
    py: Python<'py>,
    n: &Bound<'py, PyAny>,
    i: &Bound<'py, PyAny>,
    j: &Bound<'py, PyAny>,
    w: &Bound<'py, PyAny>,
    keep_zero_length: bool,
) -> PyResult<DiagramArrays<'py>> {
    let n = count(n, "n")?;
    let e = Edges::new(i, j, w)?;
    let g = e.graph(n);
    let options = PersistenceOptions { keep_zero_length };
    let d = py.detach(|| with_persistence(|ws| ws.compute(g, &options))).map_err(value_error)?;
    Ok(diagram_arrays(py, &d))
}

/// The loss settings from the Python arguments.
fn loss_config(beta: (i64, i64), eps: f64) -> PyResult<LossConfig> {
    let target = |key: &str, v: i64| {
        usize::try_from(v).map_err(|_| {
            value_error(topology::Error::Config { key: key.into(), value: v.to_string(), limit: "must be >= 0".into() })
        })
    };
    let config = LossConfig { epsilon: eps, beta0: target("beta0", beta.0)?, beta1: target("beta1", beta.1)? };
    config.validate().map_err(value_error)?;
    Ok(config)
}

/// The topological loss L_topo = L_0 + L_1 and dL/dw per edge.
#[pyfunction]
#[pyo3(signature = (n, i, j, w, beta = (1, 0), eps = 1e-4, normalise = true))]
fn topo_loss<'py>(
    py: Python<'py>,
    n: &Bound<'py, PyAny>,
    i: &Bound<'py, PyAny>,
    j: &Bound<'py, PyAny>,
    w: &Bound<'py, PyAny>,
    beta: (i64, i64),
    eps: f64,
    normalise: bool,
) -> PyResult<(f64, Bound<'py, PyArray1<f64>>)> {
    let n = count(n, "n")?;
    let config = loss_config(beta, eps)?;
    let e = Edges::new(i, j, w)?;
    let g = e.graph(n);
    let (value, grad) = py
        .detach(|| -> topology::Result<(f64, Vec<f64>)> {
            if normalise {
                let loss = with_loss(|ws| ws.loss(g, &config))?;
                Ok((loss.value, loss.grad_raw))
            } else {
                // The weights are the filtration values themselves (in [0, 1]).
                let options = PersistenceOptions { keep_zero_length: false };
                let d = with_persistence(|ws| ws.compute(g, &options))?;
                let (l0, l1, terms) = topology::loss_of_diagram(&d, &config);
                Ok((l0 + l1, topology::gradient_normalised(&terms, g.edges())))
            }
        })
        .map_err(value_error)?;
    Ok((value, PyArray1::from_vec(py, grad)))
}

/// The `match` loss: W2² between the diagrams of weights `w` and `target` on one graph,
/// and its gradient with respect to `w`.
#[pyfunction]
#[pyo3(signature = (n, i, j, w, target))]
fn match_loss<'py>(
    py: Python<'py>,
    n: &Bound<'py, PyAny>,
    i: &Bound<'py, PyAny>,
    j: &Bound<'py, PyAny>,
    w: &Bound<'py, PyAny>,
    target: &Bound<'py, PyAny>,
) -> PyResult<(f64, Bound<'py, PyArray1<f64>>)> {
    let n = count(n, "n")?;
    let e = Edges::new(i, j, w)?;
    let t = floats(target, "target")?;
    if t.len() != e.w.len() {
        return Err(value_error(format!("target has {} weights, w has {}", t.len(), e.w.len())));
    }
    let g = e.graph(n);
    let gt = GraphRef { w: t.as_slice(), ..g };
    let (value, grad) = py
        .detach(|| -> topology::Result<(f64, Vec<f64>)> {
            // Zero-length bars kept, as the matching of H0 deaths requires.
            let options = PersistenceOptions { keep_zero_length: true };
            let (pred, truth) = with_persistence(|ws| -> topology::Result<_> {
                Ok((ws.compute(g, &options)?, ws.compute(gt, &options)?))
            })?;
            let m = topology::match_loss(&pred, &truth);
            Ok((m.value, topology::match_gradient(&m.terms, g.edges())))
        })
        .map_err(value_error)?;
    Ok((value, PyArray1::from_vec(py, grad)))
}

/// The periodic pairs i < j closer than `cutoff` in a square box of side `side`, sorted
/// by (i, j), with the minimum-image r_i − r_j.
#[pyfunction]
#[pyo3(signature = (positions, side, cutoff))]
#[allow(clippy::type_complexity)]
fn neighbours<'py>(
    py: Python<'py>,
    positions: &Bound<'py, PyAny>,
    side: f64,
    cutoff: f64,
) -> PyResult<(
    Bound<'py, PyArray1<u32>>,
    Bound<'py, PyArray1<u32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
)> {
    let p = points(positions, "positions")?;
    let ps = p.as_slice();
    let pairs = py
        .detach(|| -> graph::Result<Vec<graph::Pair>> {
            let periodic = graph::Periodic::new(side)?;
            let mut search = graph::NeighbourSearch::new(periodic, cutoff, ps.len(), graph::Method::Cells)?;
            Ok(search.rebuild_points(ps)?.to_sorted_vec())
        })
        .map_err(value_error)?;
    Ok((
        PyArray1::from_vec(py, pairs.iter().map(|p| p.i).collect()),
        PyArray1::from_vec(py, pairs.iter().map(|p| p.j).collect()),
        PyArray1::from_vec(py, pairs.iter().map(|p| p.dx).collect()),
        PyArray1::from_vec(py, pairs.iter().map(|p| p.dy).collect()),
    ))
}

/// A trajectory file (GSD, LAMMPS dump, CSV or Parquet, by extension) as the columns
/// `step, id, x, y, theta, f_x, f_y` of the `particles` table (forces NaN when the file
/// has none), positions wrapped into the box of side `side`.
#[pyfunction]
#[pyo3(signature = (path, side))]
fn read_trajectory<'py>(py: Python<'py>, path: std::path::PathBuf, side: f64) -> PyResult<Bound<'py, PyDict>> {
    let (t, _) = py.detach(|| shared::import::import_trajectory(&path, side)).map_err(value_error)?;
    let out = PyDict::new(py);
    out.set_item("step", PyArray1::from_vec(py, t.step))?;
    out.set_item("id", PyArray1::from_vec(py, t.id))?;
    for (name, col) in [("x", t.x), ("y", t.y), ("theta", t.theta), ("f_x", t.f_x), ("f_y", t.f_y)] {
        out.set_item(name, PyArray1::from_vec(py, col))?;
    }
    Ok(out)
}

/// The graph-level descriptors (the `descriptors` table's columns after run and step),
/// and, on request, the per-node and per-edge metrics.
#[pyfunction]
#[pyo3(signature = (n, i, j, w, positions = None, theta = None, side = None, seed = 0, forces = None,
                    node_metrics = false, edge_metrics = false, louvain_seeds = 5))]
fn descriptors<'py>(
    py: Python<'py>,
    n: &Bound<'py, PyAny>,
    i: &Bound<'py, PyAny>,
    j: &Bound<'py, PyAny>,
    w: &Bound<'py, PyAny>,
    positions: Option<&Bound<'py, PyAny>>,
    theta: Option<&Bound<'py, PyAny>>,
    side: Option<f64>,
    seed: u64,
    forces: Option<&Bound<'py, PyAny>>,
    node_metrics: bool,
    edge_metrics: bool,
    louvain_seeds: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let n = count(n, "n")?;
    let e = Edges::new(i, j, w)?;
    let positions = positions.map(|p| points(p, "positions")).transpose()?;
    let theta = theta.map(|t| floats(t, "theta")).transpose()?;
    let forces = forces.map(|f| points(f, "forces")).transpose()?;
    if let Some(p) = &positions
        && p.as_slice().len() != n
    {
        return Err(value_error(format!("positions has {} rows, expected n = {n}", p.as_slice().len())));
    }
    if side.is_some() && positions.is_none() {
        return Err(value_error("box: the box only matters with positions (for the edge lengths)"));
    }
    if let Some(f) = &forces
        && f.as_slice().len() != e.w.len()
    {
        return Err(value_error(format!(
            "forces has {} rows, expected one per edge ({})",
            f.as_slice().len(),
            e.w.len()
        )));
    }
    if theta.is_some() && forces.is_none() && positions.is_none() {
        return Err(value_error(
            "theta: the force alignment needs the pair forces: pass forces, or positions for central forces",
        ));
    }
    if forces.is_some() && theta.is_none() {
        return Err(value_error("forces: the pair forces only enter the force alignment, which needs theta"));
    }
    let periodic = side.map(graph::Periodic::new).transpose().map_err(value_error)?;
    let cfg = AnalysisConfig { seed, node_metrics, edge_metrics, louvain_seeds, ..AnalysisConfig::default() };
    let (is, js, ws) = (e.i.as_slice(), e.j.as_slice(), e.w.as_slice());
    let ps = positions.as_ref().map(|p| p.as_slice());
    let th = theta.as_ref().map(|t| t.as_slice());
    let fs = forces.as_ref().map(|f| f.as_slice());
    let (g, a) = py
        .detach(|| -> analysis::Result<(Graph, analysis::Analysis)> {
            let pairs: Vec<(u32, u32)> = is.iter().zip(js).map(|(&a, &b)| (a, b)).collect();
            let g = Graph::new(n, &pairs, Some(ws))?;
            // r_i − r_j per input edge (ids are checked by Graph::new).
            let disp: Option<Vec<[f64; 2]>> = ps.map(|p| {
                pairs
                    .iter()
                    .map(|&(a, b)| {
                        let (ra, rb) = (p[a as usize], p[b as usize]);
                        match periodic {
                            Some(box_) => box_.displacement(ra, rb),
                            None => [ra[0] - rb[0], ra[1] - rb[1]],
                        }
                    })
                    .collect()
            });
            let dist: Option<Vec<f64>> = disp.as_ref().map(|d| d.iter().map(|v| v[0].hypot(v[1])).collect());
            let net: Option<Vec<[f64; 2]>> = th.map(|_| {
                let mut net = vec![[0.0f64; 2]; n];
                for (k, &(a, b)) in pairs.iter().enumerate() {
                    let f = match (fs, &disp) {
                        (Some(f), _) => f[k],
                        (None, Some(d)) => {
                            // A central repulsive force of magnitude w along r_i − r_j.
                            let r = d[k][0].hypot(d[k][1]);
                            if r > 0.0 { [ws[k] * d[k][0] / r, ws[k] * d[k][1] / r] } else { [0.0, 0.0] }
                        }
                        (None, None) => unreachable!("checked above: theta comes with forces or positions"),
                    };
                    net[a as usize][0] += f[0];
                    net[a as usize][1] += f[1];
                    net[b as usize][0] -= f[0];
                    net[b as usize][1] -= f[1];
                }
                net
            });
            let nodes = match (th, &net) {
                (Some(theta), Some(force)) => Some(NodeData { theta, force }),
                _ => None,
            };
            let a = analyse(&g, dist.as_deref(), nodes, &cfg)?;
            Ok((g, a))
        })
        .map_err(value_error)?;
    let out = PyDict::new(py);
    let d = &a.descriptors;
    // The `descriptors` table's columns after `run` and `step`, in its order.
    for &name in &shared::tables::DESCRIPTORS_COLUMNS[2..] {
        let value: Bound<'py, PyAny> = match name {
            "nodes" => d.nodes.into_pyobject(py)?.into_any(),
            "edges" => d.edges.into_pyobject(py)?.into_any(),
            "mean_degree" => d.mean_degree.into_pyobject(py)?.into_any(),
            "median_degree" => d.median_degree.into_pyobject(py)?.into_any(),
            "avg_clustering" => d.avg_clustering.into_pyobject(py)?.into_any(),
            "avg_clustering_weighted" => d.avg_clustering_weighted.into_pyobject(py)?.into_any(),
            "assortativity" => d.assortativity.into_pyobject(py)?.into_any(),
            "spectral_gap" => d.spectral_gap.into_pyobject(py)?.into_any(),
            "spectral_gap_weighted" => d.spectral_gap_weighted.into_pyobject(py)?.into_any(),
            "algebraic_connectivity" => d.algebraic_connectivity.into_pyobject(py)?.into_any(),
            "modularity" => d.modularity.into_pyobject(py)?.into_any(),
            "modularity_std" => d.modularity_std.into_pyobject(py)?.into_any(),
            "modularity_unweighted" => d.modularity_unweighted.into_pyobject(py)?.into_any(),
            "modularity_unweighted_std" => d.modularity_unweighted_std.into_pyobject(py)?.into_any(),
            "force_alignment_variance" => d.force_alignment_variance.into_pyobject(py)?.into_any(),
            "interaction_strength" => d.interaction_strength.into_pyobject(py)?.into_any(),
            "avg_edge_distance" => d.avg_edge_distance.into_pyobject(py)?.into_any(),
            "distance_variance" => d.distance_variance.into_pyobject(py)?.into_any(),
            "triangles" => d.triangles.into_pyobject(py)?.into_any(),
            "avg_shortest_path" => d.avg_shortest_path.into_pyobject(py)?.into_any(),
            "connected" => d.connected.into_pyobject(py)?.to_owned().into_any(),
            "components" => d.components.into_pyobject(py)?.into_any(),
            "largest_component" => d.largest_component.into_pyobject(py)?.into_any(),
            "rich_club" => d.rich_club.into_pyobject(py)?.into_any(),
            other => {
                return Err(pyo3::exceptions::PyRuntimeError::new_err(format!(
                    "the descriptors table has a column `{other}` that activeforce.descriptors does not know"
                )));
            }
        };
        out.set_item(name, value)?;
    }
    if node_metrics {
        let m = a.nodes;
        let nm = PyDict::new(py);
        nm.set_item("degree", PyArray1::from_vec(py, m.degree.iter().map(|&k| k as u64).collect()))?;
        nm.set_item("clustering", PyArray1::from_vec(py, m.clustering))?;
        nm.set_item("closeness", PyArray1::from_vec(py, m.closeness))?;
        nm.set_item("betweenness", PyArray1::from_vec(py, m.betweenness))?;
        nm.set_item("eigenvector", PyArray1::from_vec(py, m.eigenvector))?;
        nm.set_item("katz", PyArray1::from_vec(py, m.katz))?;
        out.set_item("node_metrics", nm)?;
    }
    if edge_metrics {
        let em = PyDict::new(py);
        em.set_item("i", PyArray1::from_vec(py, g.edges().iter().map(|e| e.0).collect()))?;
        em.set_item("j", PyArray1::from_vec(py, g.edges().iter().map(|e| e.1).collect()))?;
        em.set_item("ricci", PyArray1::from_vec(py, a.ricci))?;
        out.set_item("edge_metrics", em)?;
    }
    Ok(out)
}

/// A seeded random geometric graph in a periodic box at density 1 (the topology crate's
/// benchmark graphs): (i, j, w, positions, side, cutoff).
#[pyfunction]
#[pyo3(signature = (n, mean_degree = 28.0, weights = "smooth", seed = 7))]
#[allow(clippy::type_complexity)]
fn random_geometric_graph<'py>(
    py: Python<'py>,
    n: &Bound<'py, PyAny>,
    mean_degree: f64,
    weights: &str,
    seed: u64,
) -> PyResult<(
    Bound<'py, PyArray1<u32>>,
    Bound<'py, PyArray1<u32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, numpy::PyArray2<f64>>,
    f64,
    f64,
)> {
    use topology::generate::WeightKind;
    let n = count(n, "n")?;
    let kind = match weights {
        "smooth" => WeightKind::Smooth,
        "uniform" => WeightKind::Uniform,
        other => return Err(value_error(format!("weights = {other:?}: must be \"smooth\" or \"uniform\""))),
    };
    if !(mean_degree.is_finite() && mean_degree > 0.0) {
        return Err(value_error(format!("mean_degree = {mean_degree}: must be finite and > 0")));
    }
    if n == 0 {
        return Err(value_error("n = 0: must be >= 1"));
    }
    let g = py.detach(|| topology::generate::random_geometric_graph(n, mean_degree, kind, seed));
    let xy: Vec<f64> = g.x.iter().zip(&g.y).flat_map(|(&x, &y)| [x, y]).collect();
    let positions = PyArray1::from_vec(py, xy).reshape([n, 2])?;
    Ok((
        PyArray1::from_vec(py, g.i),
        PyArray1::from_vec(py, g.j),
        PyArray1::from_vec(py, g.w),
        positions,
        g.side,
        g.cutoff,
    ))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("STAGES", run::stage_names())?;
    m.add_function(wrap_pyfunction!(persistence, m)?)?;
    m.add_function(wrap_pyfunction!(topo_loss, m)?)?;
    m.add_function(wrap_pyfunction!(match_loss, m)?)?;
    m.add_function(wrap_pyfunction!(neighbours, m)?)?;
    m.add_function(wrap_pyfunction!(read_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(descriptors, m)?)?;
    m.add_function(wrap_pyfunction!(random_geometric_graph, m)?)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_class::<model::EgnnModel>()?;
    Ok(())
}
