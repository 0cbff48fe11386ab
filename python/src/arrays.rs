//! numpy arrays in: borrowed without a copy when they already have the dtype and layout the
//! crates take (`uint32` ids, `float64` values, C-contiguous), converted explicitly
//! otherwise (other integer dtypes, `float32`, strided views), refused with a
//! `ValueError` naming the argument when no conversion is exact.

use numpy::{
    Element, PyArray1, PyArray2, PyArrayDescrMethods, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArray, PyUntypedArrayMethods, dtype,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A `ValueError` carrying `message`.
pub fn value_error(message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(message.to_string())
}

/// A 1-D column: the caller's array itself, or a converted copy.
#[derive(Debug)]
pub enum Column<'py, T: Element> {
    /// The caller's C-contiguous array, borrowed read-only.
    View(PyReadonlyArray1<'py, T>),
    /// A copy (another dtype, or a strided view).
    Owned(Vec<T>),
}

impl<T: Element> Column<'_, T> {
    /// The values as one slice.
    pub fn as_slice(&self) -> &[T] {
        match self {
            Column::View(a) => a.as_slice().expect("checked contiguous when the column was made"),
            Column::Owned(v) => v,
        }
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.as_slice().len()
    }
}

/// `obj` as a numpy array with `ndim` dimensions, or a `ValueError` naming `name`.
fn array<'a, 'py>(obj: &'a Bound<'py, PyAny>, name: &str, ndim: usize) -> PyResult<&'a Bound<'py, PyUntypedArray>> {
    let arr = obj.cast::<PyUntypedArray>().map_err(|_| {
        let kind = obj.get_type().name().map_or_else(|_| "?".to_string(), |n| n.to_string());
        value_error(format!("{name}: expected a numpy array, got {kind}"))
    })?;
    if arr.ndim() != ndim {
        return Err(value_error(format!(
            "{name}: expected a {ndim}-D array, got one with {} dimension(s) (shape {:?})",
            arr.ndim(),
            arr.shape()
        )));
    }
    Ok(arr)
}

/// Read-only access to a typed 1-D array, as a view when contiguous, else copied.
fn column_of<'py, T: Element + Copy>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Column<'py, T>> {
    let a = obj
        .cast::<PyArray1<T>>()
        .map_err(|e| value_error(format!("{name}: {e}")))?
        .try_readonly()
        .map_err(|e| value_error(format!("{name}: {e}")))?;
    if a.as_slice().is_ok() {
        return Ok(Column::View(a));
    }
    Ok(Column::Owned(a.as_array().iter().copied().collect()))
}

/// Node ids: `uint32` borrowed; any other integer dtype converted, each value checked to
/// lie in 0..u32::MAX (the crates then check it against the node count).
pub fn ids<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Column<'py, u32>> {
    let py = obj.py();
    let dt = array(obj, name, 1)?.dtype();
    if dt.is_equiv_to(&dtype::<u32>(py)) {
        return column_of::<u32>(obj, name);
    }
    macro_rules! convert {
        ($($t:ty),*) => {$(
            if dt.is_equiv_to(&dtype::<$t>(py)) {
                let a = obj
                    .cast::<PyArray1<$t>>()
                    .map_err(|e| value_error(format!("{name}: {e}")))?
                    .try_readonly()
                    .map_err(|e| value_error(format!("{name}: {e}")))?;
                let view = a.as_array();
                let mut out = Vec::with_capacity(view.len());
                for (k, &x) in view.iter().enumerate() {
                    match u32::try_from(x) {
                        Ok(id) if id < u32::MAX => out.push(id),
                        _ => {
                            return Err(value_error(format!(
                                "{name}[{k}] = {x}: a node id must be an integer in 0..{}",
                                u32::MAX
                            )))
                        }
                    }
                }
                return Ok(Column::Owned(out));
            }
        )*};
    }
    convert!(i64, i32, u64, i16, u16, i8, u8);
    Err(value_error(format!("{name}: dtype {dt} is not an integer dtype; pass node ids as int32, int64 or uint32")))
}

/// Real values: `float64` borrowed, `float32` converted (exactly); anything else refused.
pub fn floats<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Column<'py, f64>> {
    let py = obj.py();
    let dt = array(obj, name, 1)?.dtype();
    if dt.is_equiv_to(&dtype::<f64>(py)) {
        return column_of::<f64>(obj, name);
    }
    if dt.is_equiv_to(&dtype::<f32>(py)) {
        let a = column_of::<f32>(obj, name)?;
        return Ok(Column::Owned(a.as_slice().iter().map(|&x| f64::from(x)).collect()));
    }
    Err(value_error(format!("{name}: dtype {dt} is not a floating-point dtype; pass float64 (or float32) values")))
}

/// An (N, 2) array of points: the caller's C-contiguous `float64` array, or a copy.
#[derive(Debug)]
pub enum Points<'py> {
    /// The caller's array, borrowed read-only.
    View(PyReadonlyArray2<'py, f64>),
    /// A copy (`float32`, or not C-contiguous).
    Owned(Vec<[f64; 2]>),
}

impl Points<'_> {
    /// The points as `[x, y]` pairs.
    pub fn as_slice(&self) -> &[[f64; 2]] {
        match self {
            Points::View(a) => {
                let flat = a.as_slice().expect("checked C-contiguous when the points were made");
                flat.as_chunks::<2>().0
            }
            Points::Owned(v) => v,
        }
    }
}

/// (N, 2) points of dtype `float64` (borrowed when C-contiguous) or `float32`.
pub fn points<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Points<'py>> {
    let py = obj.py();
    let arr = array(obj, name, 2)?;
    if arr.shape()[1] != 2 {
        return Err(value_error(format!("{name}: expected shape (N, 2), got {:?}", arr.shape())));
    }
    let dt = arr.dtype();
    let c_contiguous = arr.is_c_contiguous();
    macro_rules! copy {
        ($t:ty) => {{
            let a = obj
                .cast::<PyArray2<$t>>()
                .map_err(|e| value_error(format!("{name}: {e}")))?
                .try_readonly()
                .map_err(|e| value_error(format!("{name}: {e}")))?;
            let view = a.as_array();
            Points::Owned(view.rows().into_iter().map(|r| [f64::from(r[0]), f64::from(r[1])]).collect())
        }};
    }
    if dt.is_equiv_to(&dtype::<f64>(py)) {
        if c_contiguous {
            let a = obj
                .cast::<PyArray2<f64>>()
                .map_err(|e| value_error(format!("{name}: {e}")))?
                .try_readonly()
                .map_err(|e| value_error(format!("{name}: {e}")))?;
            if a.as_slice().is_ok() {
                return Ok(Points::View(a));
            }
        }
        return Ok(copy!(f64));
    }
    if dt.is_equiv_to(&dtype::<f32>(py)) {
        return Ok(copy!(f32));
    }
    Err(value_error(format!("{name}: dtype {dt} is not a floating-point dtype; pass float64 (or float32) values")))
}

/// A node count: a non-negative integer.
pub fn count(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<usize> {
    let n: i64 = obj.extract().map_err(|_| {
        value_error(format!(
            "{name}: expected a non-negative integer, got {}",
            obj.repr().map_or("?".into(), |r| r.to_string())
        ))
    })?;
    usize::try_from(n).map_err(|_| value_error(format!("{name} = {n}: must be >= 0")))
}
