//! Typed columns of user-supplied tables (CSV with a header, or Parquet), for the readers
//! of trajectories and edge lists. A column may have any integer or numeric Arrow type;
//! it is cast to `u64` or `f64`, and empty cells, negative ids and wrong types are
//! reported as a problem text that each reader wraps in its own error, naming the file
//! and the column.

use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use arrow::array::{Array, ArrayRef, Float64Array, UInt64Array};
use arrow::compute::cast;
use arrow::datatypes::DataType;
use arrow::record_batch::RecordBatch;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use crate::error::{Error, Result};

/// Reads a table as record batches: `.parquet` / `.pq` as Parquet, anything else as CSV
/// with a header whose column types are inferred from the whole file.
pub fn read_batches(path: &Path) -> Result<Vec<RecordBatch>> {
    crate::io::contain_panics(path, || read_batches_unguarded(path))
}

fn read_batches_unguarded(path: &Path) -> Result<Vec<RecordBatch>> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if ext == "parquet" || ext == "pq" {
        let file = File::open(path).map_err(|e| Error::io(path, e))?;
        let reader = ParquetRecordBatchReaderBuilder::try_new(file)
            .and_then(|b| b.build())
            .map_err(|e| Error::format(path, e))?;
        reader.map(|b| b.map_err(|e| Error::format(path, e))).collect()
    } else {
        use arrow::csv::ReaderBuilder;
        use arrow::csv::reader::Format;
        let format = Format::default().with_header(true);
        let mut file = File::open(path).map_err(|e| Error::io(path, e))?;
        let (schema, _) = format.infer_schema(&mut file, None).map_err(|e| Error::format(path, e))?;
        let file = File::open(path).map_err(|e| Error::io(path, e))?;
        let reader =
            ReaderBuilder::new(Arc::new(schema)).with_format(format).build(file).map_err(|e| Error::format(path, e))?;
        reader.map(|b| b.map_err(|e| Error::format(path, e))).collect()
    }
}

/// The column `name` of `batch`, if present.
pub fn find(batch: &RecordBatch, name: &str) -> Option<ArrayRef> {
    batch.schema().index_of(name).ok().map(|idx| batch.column(idx).clone())
}

/// The integer column `name` as `u64` (`None` when absent); `Err` holds the problem.
pub fn u64_column(batch: &RecordBatch, name: &str) -> std::result::Result<Option<UInt64Array>, String> {
    let Some(col) = find(batch, name) else { return Ok(None) };
    if !col.data_type().is_integer() {
        return Err(format!("has type {}, expected an integer", col.data_type()));
    }
    if col.null_count() > 0 {
        return Err("holds empty values".into());
    }
    let casted = cast(&col, &DataType::UInt64).map_err(|e| e.to_string())?;
    if casted.null_count() > 0 {
        return Err("holds negative values".into());
    }
    Ok(Some(casted.as_any().downcast_ref::<UInt64Array>().expect("cast to UInt64").clone()))
}

/// The numeric column `name` as `f64` (`None` when absent); `Err` holds the problem.
pub fn f64_column(batch: &RecordBatch, name: &str) -> std::result::Result<Option<Float64Array>, String> {
    let Some(col) = find(batch, name) else { return Ok(None) };
    if !col.data_type().is_numeric() {
        return Err(format!("has type {}, expected a number", col.data_type()));
    }
    let casted = cast(&col, &DataType::Float64).map_err(|e| e.to_string())?;
    if casted.null_count() > 0 {
        return Err("holds empty values".into());
    }
    Ok(Some(casted.as_any().downcast_ref::<Float64Array>().expect("cast to Float64").clone()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_are_cast_and_their_problems_named() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        std::fs::write(&path, "a,b,c,d\n1,0.5,x,-1\n2,1.5,y,3\n").unwrap();
        let batches = read_batches(&path).unwrap();
        let b = &batches[0];
        assert_eq!(u64_column(b, "a").unwrap().unwrap().values().to_vec(), [1, 2]);
        assert_eq!(f64_column(b, "b").unwrap().unwrap().values().to_vec(), [0.5, 1.5]);
        assert_eq!(f64_column(b, "a").unwrap().unwrap().values().to_vec(), [1.0, 2.0]);
        assert!(u64_column(b, "missing").unwrap().is_none());
        assert!(u64_column(b, "b").unwrap_err().contains("expected an integer"));
        assert!(f64_column(b, "c").unwrap_err().contains("expected a number"));
        assert_eq!(u64_column(b, "d").unwrap_err(), "holds negative values");
    }
}
