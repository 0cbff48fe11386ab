//! `activeforce.EgnnModel`: a trained EGNN checkpoint's burn-free forward pass
//! (`egnn::infer`) over numpy arrays, and its weights for other frameworks.

use std::sync::Mutex;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{floats, ids, value_error};

/// A trained EGNN (the checkpoint's EGNN part) ready to predict pair forces.
#[pyclass(module = "activeforce._native")]
pub struct EgnnModel {
    inference: Mutex<egnn::infer::Inference>,
    label: String,
}

#[pymethods]
impl EgnnModel {
    /// Loads the checkpoint directory `path` (e.g. `out/paper/pinn/egnn`).
    #[new]
    fn new(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        let model = py.detach(|| pinn::transfer::Model::load(&path)).map_err(value_error)?;
        let inference = egnn::infer::Inference::new(&model.trained.model.egnn, &model.trained.scaling);
        Ok(Self { inference: Mutex::new(inference), label: model.label() })
    }

    /// `<checkpoint folder>@<training scene>`.
    #[getter]
    fn label(&self) -> String {
        self.label.clone()
    }

    /// Pair forces f_ij (on i) `[P, 2]`, per-particle forces `[N, 2]`, interactions
    /// Σ_j f_ij `[N, 2]` and the learned propulsion `[N, 2]` for angles `theta` `[N]` and
    /// pairs `i, j` with minimum-image separations `dx, dy` = r_i − r_j.
    #[allow(clippy::too_many_arguments)]
    fn forward<'py>(
        &self,
        py: Python<'py>,
        theta: &Bound<'py, PyAny>,
        i: &Bound<'py, PyAny>,
        j: &Bound<'py, PyAny>,
        dx: &Bound<'py, PyAny>,
        dy: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (theta, i, j) = (floats(theta, "theta")?, ids(i, "i")?, ids(j, "j")?);
        let (dx, dy) = (floats(dx, "dx")?, floats(dy, "dy")?);
        let (t, ii, jj, xx, yy) = (theta.as_slice(), i.as_slice(), j.as_slice(), dx.as_slice(), dy.as_slice());
        let (n, p) = (t.len(), ii.len());
        if jj.len() != p || xx.len() != p || yy.len() != p {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "i, j, dx, dy must have one length; got {p}, {}, {}, {}",
                jj.len(),
                xx.len(),
                yy.len()
            )));
        }
        for k in 0..p {
            let (a, b) = (ii[k] as usize, jj[k] as usize);
            let r2 = xx[k] * xx[k] + yy[k] * yy[k];
            if a >= n || b >= n || a == b || !(r2.is_finite() && r2 > 0.0) {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "pair {k} = ({a}, {b}) with |r|² = {r2}: need distinct ids < N = {n} and a finite, non-zero separation"
                )));
            }
        }
        let mut inference = self.inference.lock().map_err(|_| value_error("the model's lock is poisoned"))?;
        let engine: &mut egnn::infer::Inference = &mut inference;
        py.detach(|| engine.run_with(t, p, |k| ([ii[k], jj[k]], [xx[k], yy[k]])));
        let out = PyDict::new(py);
        let rows = |v: &[[f64; 2]]| -> PyResult<Bound<'py, PyArray2<f64>>> {
            Ok(PyArray1::from_iter(py, v.iter().flatten().copied()).reshape([v.len(), 2])?)
        };
        out.set_item("pair_force", rows(&inference.pair_force)?)?;
        out.set_item("force", rows(&inference.force)?)?;
        out.set_item("interaction", rows(&inference.interaction)?)?;
        out.set_item("propulsion", rows(&inference.propulsion_force)?)?;
        Ok(out)
    }

    /// The weights as a dict of float32 arrays (names and layout in `egnn::infer`:
    /// `y = x @ weight + bias`) plus the scaling: `feature_mean`, `feature_std` `[5]`,
    /// `pair_scale`, `force_scale`, `mean_degree`.
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let inference = self.inference.lock().map_err(|_| value_error("the model's lock is poisoned"))?;
        let out = PyDict::new(py);
        for (name, shape, values) in inference.weights() {
            out.set_item(name, PyArray1::from_vec(py, values).reshape(shape)?)?;
        }
        let s = inference.scaling();
        out.set_item("feature_mean", PyArray1::from_vec(py, s.feature_mean.to_vec()))?;
        out.set_item("feature_std", PyArray1::from_vec(py, s.feature_std.to_vec()))?;
        out.set_item("pair_scale", s.pair_scale)?;
        out.set_item("force_scale", s.force_scale)?;
        out.set_item("mean_degree", s.mean_degree)?;
        Ok(out)
    }
}
