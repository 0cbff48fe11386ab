//! Round trip of every table through Parquet, and rejection of wrong or missing columns
//! with an error that names the column and the file.

use std::path::Path;
use std::sync::Arc;

use arrow::array::{ArrayRef, BooleanArray, Float64Array, Int64Array, StringArray, UInt32Array, UInt64Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use parquet::arrow::ArrowWriter;
use shared::io::{read_provenance, read_table, stage_table, write_table};
use shared::tables::*;
use shared::{Provenance, Table};

/// A batch of `rows` deterministic rows for any schema; nullable float columns get a
/// null in row 1 (NaN in memory), to check the NaN ↔ null mapping.
fn synthetic_batch(schema: &Schema, rows: usize) -> RecordBatch {
    let columns: Vec<ArrayRef> = schema
        .fields()
        .iter()
        .enumerate()
        .map(|(c, f)| -> ArrayRef {
            match f.data_type() {
                DataType::UInt32 => Arc::new(UInt32Array::from_iter_values((0..rows as u32).map(|r| r * 3 + c as u32))),
                DataType::UInt64 => Arc::new(UInt64Array::from_iter_values((0..rows as u64).map(|r| r * 7 + c as u64))),
                DataType::Int64 => Arc::new(Int64Array::from_iter_values((0..rows as i64).map(|r| r - 1))),
                DataType::Boolean => Arc::new(BooleanArray::from_iter((0..rows).map(|r| Some(r % 2 == 0)))),
                DataType::Utf8 => Arc::new(StringArray::from_iter_values((0..rows).map(|r| format!("run-{r}")))),
                DataType::Float64 => Arc::new(Float64Array::from_iter((0..rows).map(|r| {
                    if f.is_nullable() && r == 1 { None } else { Some(0.1 * r as f64 - 1.0 / (c as f64 + 3.0)) }
                }))),
                other => panic!("no synthetic data for {other}"),
            }
        })
        .collect();
    RecordBatch::try_new(Arc::new(schema.clone()), columns).unwrap()
}

fn round_trip<T: Table + std::fmt::Debug>(dir: &Path) {
    let path = dir.join(format!("{}.parquet", T::NAME));
    let batch = synthetic_batch(&T::schema(), 5);
    let table = T::from_batch(&batch, &path).unwrap();
    assert_eq!(table.len(), 5);
    let prov = Provenance::new("test", "0.0.0", "abc", 42);
    write_table(&path, &table, &prov).unwrap();
    let back: T = read_table(&path).unwrap();
    // Compare as Arrow batches: equal arrays, nulls included (NaN != NaN in Rust).
    assert_eq!(back.to_batch(&path).unwrap(), batch, "table {}", T::NAME);
    assert_eq!(read_provenance(&path).unwrap(), Some(prov));
}

macro_rules! for_every_table {
    ($f:ident, $dir:expr) => {
        $f::<ParticlesTable>($dir);
        $f::<PairsTable>($dir);
        $f::<FieldsTable>($dir);
        $f::<EdgesTable>($dir);
        $f::<PairPredictionsTable>($dir);
        $f::<ParticlePredictionsTable>($dir);
        $f::<PersistenceTable>($dir);
        $f::<DescriptorsTable>($dir);
        $f::<NodeMetricsTable>($dir);
        $f::<EdgeMetricsTable>($dir);
        $f::<MetricsTable>($dir);
    };
}

#[test]
fn every_table_round_trips_with_provenance() {
    let dir = tempfile::tempdir().unwrap();
    for_every_table!(round_trip, dir.path());
    assert_eq!(TABLE_NAMES.len(), 11);
}

/// Writes a Parquet file whose schema is `T`'s with column `drop` removed, or with
/// `retype` given type Utf8.
fn write_altered<T: Table>(path: &Path, drop: Option<&str>, retype: Option<&str>) {
    let batch = synthetic_batch(&T::schema(), 3);
    let mut fields = Vec::new();
    let mut cols = Vec::new();
    for (f, c) in batch.schema().fields().iter().zip(batch.columns()) {
        if Some(f.name().as_str()) == drop {
            continue;
        }
        if Some(f.name().as_str()) == retype {
            fields.push(Field::new(f.name(), DataType::Utf8, false));
            cols.push(Arc::new(StringArray::from(vec!["a", "b", "c"])) as ArrayRef);
        } else {
            fields.push(f.as_ref().clone());
            cols.push(c.clone());
        }
    }
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(schema.clone(), cols).unwrap();
    let mut w = ArrowWriter::try_new(std::fs::File::create(path).unwrap(), schema, None).unwrap();
    w.write(&batch).unwrap();
    w.close().unwrap();
}

#[test]
fn missing_column_is_named_with_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad_particles.parquet");
    write_altered::<ParticlesTable>(&path, Some("theta"), None);
    let err = read_table::<ParticlesTable>(&path).unwrap_err().to_string();
    assert!(err.contains("theta") && err.contains("bad_particles.parquet"), "{err}");
    assert!(!err.contains('\n'), "one line: {err}");
}

#[test]
fn mistyped_column_is_named_with_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad_pairs.parquet");
    write_altered::<PairsTable>(&path, None, Some("fx"));
    let err = read_table::<PairsTable>(&path).unwrap_err().to_string();
    assert!(err.contains("`fx`") && err.contains("bad_pairs.parquet") && err.contains("Utf8"), "{err}");
}

#[test]
fn null_in_a_non_nullable_column_is_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nulls.parquet");
    let schema = Arc::new(Schema::new(vec![
        Field::new("step", DataType::UInt64, true),
        Field::new("i", DataType::UInt32, false),
        Field::new("j", DataType::UInt32, false),
        Field::new("fx", DataType::Float64, true),
        Field::new("fy", DataType::Float64, false),
    ]));
    let batch = RecordBatch::try_new(
        schema.clone(),
        vec![
            Arc::new(UInt64Array::from(vec![1, 1])),
            Arc::new(UInt32Array::from(vec![0, 0])),
            Arc::new(UInt32Array::from(vec![1, 2])),
            Arc::new(Float64Array::from(vec![Some(1.0), None])),
            Arc::new(Float64Array::from(vec![0.0, 0.0])),
        ],
    )
    .unwrap();
    let mut w = ArrowWriter::try_new(std::fs::File::create(&path).unwrap(), schema, None).unwrap();
    w.write(&batch).unwrap();
    w.close().unwrap();
    let err = read_table::<PairsTable>(&path).unwrap_err().to_string();
    assert!(err.contains("`fx`") && err.contains("null"), "{err}");
}

#[test]
fn columns_of_unequal_length_are_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("pairs.parquet");
    let table = PairsTable { step: vec![1, 1], i: vec![0, 0], j: vec![1, 2], fx: vec![0.0], fy: vec![0.0, 0.0] };
    let err = write_table(&path, &table, &Provenance::default()).unwrap_err().to_string();
    assert!(err.contains("`fx`"), "{err}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "nothing written");
}

#[test]
fn interrupted_write_leaves_no_file_under_the_final_name() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("pairs.parquet");
    let table = PairsTable { step: vec![1], i: vec![0], j: vec![1], fx: vec![0.5], fy: vec![-0.5] };
    let staged = stage_table(&path, &table, &Provenance::default()).unwrap();
    // Written and synced, not renamed: the final name does not exist yet.
    assert!(staged.tmp().exists());
    assert!(!path.exists());
    // The process "dies" here: the staged file is dropped without commit.
    drop(staged);
    assert!(!path.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "temporary file removed");
    // A completed write replaces an older table atomically.
    write_table(&path, &table, &Provenance::default()).unwrap();
    let back: PairsTable = read_table(&path).unwrap();
    assert_eq!(back, table);
}

#[test]
fn empty_table_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("edges.parquet");
    write_table(&path, &EdgesTable::default(), &Provenance::default()).unwrap();
    let back: EdgesTable = read_table(&path).unwrap();
    assert!(back.is_empty());
}

#[test]
fn split_off_then_append_restores_the_table() {
    let batch = synthetic_batch(&PairPredictionsTable::schema(), 5);
    let whole = PairPredictionsTable::from_batch(&batch, Path::new("x.parquet")).unwrap();
    let mut head = whole.clone();
    let tail = head.split_off(2);
    assert_eq!((head.len(), tail.len()), (2, 3));
    assert_eq!(tail.step, whole.step[2..].to_vec());
    assert_eq!(tail.run, whole.run[2..].to_vec());
    head.append(tail);
    assert_eq!(head, whole);
}

/// Found by the `table` fuzz target: a Parquet file whose RLE run header overflows a
/// bit shift inside the parquet crate's decoder (a panic there, not an error). Every
/// reader must turn it into one error line naming the file.
#[test]
fn fuzz_table_rle_shift_overflow_is_an_error() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/regressions/table/rle-shift-overflow.parquet");
    let e = shared::io::read_table::<shared::tables::ParticlesTable>(&path).unwrap_err().to_string();
    assert!(e.contains("rle-shift-overflow.parquet: ") && !e.contains('\n'), "{e}");
    let _ = shared::io::read_provenance(&path);
    assert!(shared::columns::read_batches(&path).is_err());
}
