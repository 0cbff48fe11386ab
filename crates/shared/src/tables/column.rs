//! Typed conversion between Rust vectors and Arrow arrays, one impl per column type.
//!
//! Nullable float columns map NaN in memory to null on disk: null means "not known"
//! (an imported trajectory has no force labels), never a failed computation.

use std::sync::Arc;

use arrow::array::{Array, ArrayRef, BooleanArray, Float64Array, Int64Array, StringArray, UInt32Array, UInt64Array};
use arrow::datatypes::DataType;

/// A Rust type stored as one Arrow column.
pub trait ColumnType: Sized + Clone {
    /// The Arrow type of the column.
    fn data_type() -> DataType;
    /// Builds the Arrow array; `nullable` float columns write NaN as null.
    fn to_array(values: &[Self], nullable: bool) -> ArrayRef;
    /// Reads the Arrow array back. Nulls are an error unless `nullable` (then NaN).
    fn from_array(array: &dyn Array, nullable: bool) -> Result<Vec<Self>, String>;
}

fn downcast<'a, A: 'static>(array: &'a dyn Array, expected: &DataType) -> Result<&'a A, String> {
    array.as_any().downcast_ref::<A>().ok_or_else(|| format!("has type {}, expected {expected}", array.data_type()))
}

fn no_nulls(array: &dyn Array) -> Result<(), String> {
    match array.null_count() {
        0 => Ok(()),
        n => Err(format!("holds {n} null values, which this column does not allow")),
    }
}

macro_rules! primitive_column {
    ($rust:ty, $arrow:ident, $dt:expr) => {
        impl ColumnType for $rust {
            fn data_type() -> DataType {
                $dt
            }
            fn to_array(values: &[Self], _nullable: bool) -> ArrayRef {
                Arc::new($arrow::from(values.to_vec()))
            }
            fn from_array(array: &dyn Array, _nullable: bool) -> Result<Vec<Self>, String> {
                let a: &$arrow = downcast(array, &$dt)?;
                no_nulls(a)?;
                Ok(a.values().to_vec())
            }
        }
    };
}

primitive_column!(u32, UInt32Array, DataType::UInt32);
primitive_column!(u64, UInt64Array, DataType::UInt64);
primitive_column!(i64, Int64Array, DataType::Int64);

impl ColumnType for f64 {
    fn data_type() -> DataType {
        DataType::Float64
    }
    fn to_array(values: &[Self], nullable: bool) -> ArrayRef {
        if nullable && values.iter().any(|v| v.is_nan()) {
            Arc::new(values.iter().map(|v| (!v.is_nan()).then_some(*v)).collect::<Float64Array>())
        } else {
            Arc::new(Float64Array::from(values.to_vec()))
        }
    }
    fn from_array(array: &dyn Array, nullable: bool) -> Result<Vec<Self>, String> {
        let a: &Float64Array = downcast(array, &DataType::Float64)?;
        if a.null_count() == 0 {
            return Ok(a.values().to_vec());
        }
        if !nullable {
            no_nulls(a)?;
        }
        Ok(a.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
    }
}

impl ColumnType for bool {
    fn data_type() -> DataType {
        DataType::Boolean
    }
    fn to_array(values: &[Self], _nullable: bool) -> ArrayRef {
        Arc::new(BooleanArray::from(values.to_vec()))
    }
    fn from_array(array: &dyn Array, _nullable: bool) -> Result<Vec<Self>, String> {
        let a: &BooleanArray = downcast(array, &DataType::Boolean)?;
        no_nulls(a)?;
        Ok(a.iter().map(|v| v.unwrap_or(false)).collect())
    }
}

impl ColumnType for String {
    fn data_type() -> DataType {
        DataType::Utf8
    }
    fn to_array(values: &[Self], _nullable: bool) -> ArrayRef {
        Arc::new(StringArray::from_iter_values(values.iter()))
    }
    fn from_array(array: &dyn Array, _nullable: bool) -> Result<Vec<Self>, String> {
        let a: &StringArray = downcast(array, &DataType::Utf8)?;
        no_nulls(a)?;
        Ok(a.iter().map(|v| v.unwrap_or_default().to_string()).collect())
    }
}
