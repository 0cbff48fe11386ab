//! Atomic Parquet writing and schema-checked reading.
//!
//! A write goes to a temporary file in the destination folder, is fsynced, then renamed
//! over the final name (and the folder fsynced), so an interrupted run never leaves a
//! truncated table under the final name. Several tables of one stage can be staged and
//! committed together with [`commit_all`], so a failure while writing the second table
//! leaves none of them.

use std::fs::File;
use std::path::{Path, PathBuf};

use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::{Compression, Encoding, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::schema::types::ColumnPath;

use crate::error::{Error, Result};
use crate::provenance::{PROVENANCE_KEY, Provenance};
use crate::tables::Table;

/// Rows per Parquet row group.
const ROW_GROUP_ROWS: usize = 1 << 20;

/// A file written under a temporary name, not yet visible under its final name.
/// Dropping it without [`StagedFile::commit`] removes the temporary file.
#[derive(Debug)]
pub struct StagedFile {
    tmp: PathBuf,
    dest: PathBuf,
    committed: bool,
}

impl StagedFile {
    /// Creates the temporary file next to `dest` and returns it for writing.
    pub fn create(dest: &Path) -> Result<(Self, File)> {
        let dir = match dest.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        let name = dest.file_name().ok_or_else(|| Error::format(dest, "not a file path"))?;
        let tmp = dir.join(format!(".{}.{}.tmp", name.to_string_lossy(), std::process::id()));
        let file = File::create(&tmp).map_err(|e| Error::io(&tmp, e))?;
        Ok((Self { tmp, dest: dest.to_path_buf(), committed: false }, file))
    }

    /// The final path.
    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// The temporary path (for tests).
    pub fn tmp(&self) -> &Path {
        &self.tmp
    }

    /// Renames the temporary file to its final name and syncs the folder.
    pub fn commit(mut self) -> Result<()> {
        std::fs::rename(&self.tmp, &self.dest).map_err(|e| Error::io(&self.dest, e))?;
        self.committed = true;
        if let Some(dir) = self.dest.parent().filter(|d| !d.as_os_str().is_empty()) {
            // Syncing a directory is how POSIX makes a rename durable; not every
            // file system allows opening one, so failure here is not fatal.
            if let Ok(d) = File::open(dir) {
                let _ = d.sync_all();
            }
        }
        Ok(())
    }
}

impl Drop for StagedFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes `bytes` to `path` atomically: a temporary file, fsync, rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write as _;
    let (staged, mut file) = StagedFile::create(path)?;
    file.write_all(bytes).and_then(|_| file.sync_all()).map_err(|e| Error::io(staged.tmp(), e))?;
    drop(file);
    staged.commit()
}

/// Commits staged files in order. Each rename is atomic; all are staged (written and
/// synced) before the first rename, so a failed write earlier leaves no table at all.
pub fn commit_all(files: Vec<StagedFile>) -> Result<()> {
    for f in files {
        f.commit()?;
    }
    Ok(())
}

fn writer_properties<T: Table>(provenance: &Provenance) -> WriterProperties {
    let mut props = WriterProperties::builder()
        .set_compression(Compression::ZSTD(ZstdLevel::try_new(3).expect("level 3 is valid")))
        .set_max_row_group_row_count(Some(ROW_GROUP_ROWS))
        .set_key_value_metadata(Some(vec![KeyValue::new(PROVENANCE_KEY.to_string(), provenance.to_json())]));
    // Byte-stream split makes float columns smaller and faster to read and write.
    for field in T::schema().fields() {
        if matches!(field.data_type(), arrow::datatypes::DataType::Float64) {
            let col = ColumnPath::from(field.name().as_str());
            props = props
                .set_column_dictionary_enabled(col.clone(), false)
                .set_column_encoding(col, Encoding::BYTE_STREAM_SPLIT);
        }
    }
    props.build()
}

/// Writes `table` to a temporary file next to `path`, synced but not yet renamed.
pub fn stage_table<T: Table>(path: &Path, table: &T, provenance: &Provenance) -> Result<StagedFile> {
    let batch = table.to_batch(path)?;
    let (staged, file) = StagedFile::create(path)?;
    let mut writer = ArrowWriter::try_new(file, T::schema(), Some(writer_properties::<T>(provenance)))
        .map_err(|e| Error::format(path, e))?;
    writer.write(&batch).map_err(|e| Error::format(path, e))?;
    let file = writer.into_inner().map_err(|e| Error::format(path, e))?;
    file.sync_all().map_err(|e| Error::io(staged.tmp(), e))?;
    Ok(staged)
}

/// Writes `table` to `path` atomically, with `provenance` in the footer.
pub fn write_table<T: Table>(path: &Path, table: &T, provenance: &Provenance) -> Result<()> {
    stage_table(path, table, provenance)?.commit()
}

/// Reads a whole table, checking every column's presence, type and nullability.
pub fn read_table<T: Table>(path: &Path) -> Result<T> {
    contain_panics(path, || read_table_unguarded(path))
}

fn read_table_unguarded<T: Table>(path: &Path) -> Result<T> {
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| Error::format(path, e))?;
    // Check the schema up front so an empty file with a wrong schema is still rejected.
    let schema = builder.schema().clone();
    for field in T::schema().fields() {
        match schema.field_with_name(field.name()) {
            Err(_) => {
                return Err(Error::MissingColumn { path: path.into(), table: T::NAME, column: field.name().clone() });
            }
            Ok(f) if f.data_type() != field.data_type() => {
                return Err(Error::BadColumn {
                    path: path.into(),
                    table: T::NAME,
                    column: field.name().clone(),
                    problem: format!("has type {}, expected {}", f.data_type(), field.data_type()),
                });
            }
            Ok(_) => {}
        }
    }
    let reader = builder.with_batch_size(1 << 16).build().map_err(|e| Error::format(path, e))?;
    let mut table = T::default();
    for batch in reader {
        let batch = batch.map_err(|e| Error::format(path, e))?;
        table.append(T::from_batch(&batch, path)?);
    }
    Ok(table)
}

/// True when the Parquet file at `path` has exactly the columns (names, types,
/// nullability) of the table called `table`; false for an unknown table name or an
/// unreadable file. A file written before a column was added is not current.
pub fn has_current_schema(path: &Path, table: &str) -> bool {
    contain_panics(path, || Ok(has_current_schema_unguarded(path, table))).unwrap_or(false)
}

fn has_current_schema_unguarded(path: &Path, table: &str) -> bool {
    let Some(expected) = crate::tables::schema_of(table) else { return false };
    let Ok(file) = File::open(path) else { return false };
    let Ok(builder) = ParquetRecordBatchReaderBuilder::try_new(file) else { return false };
    let found = builder.schema();
    found.fields().len() == expected.fields().len()
        && found
            .fields()
            .iter()
            .zip(expected.fields())
            .all(|(a, b)| a.name() == b.name() && a.data_type() == b.data_type() && a.is_nullable() == b.is_nullable())
}

/// Reads the provenance stored in a table's footer, if any.
pub fn read_provenance(path: &Path) -> Result<Option<Provenance>> {
    contain_panics(path, || read_provenance_unguarded(path))
}

fn read_provenance_unguarded(path: &Path) -> Result<Option<Provenance>> {
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    let reader = SerializedFileReader::new(file).map_err(|e| Error::format(path, e))?;
    let meta = reader.metadata().file_metadata();
    let Some(kv) = meta.key_value_metadata() else { return Ok(None) };
    for entry in kv {
        if entry.key == PROVENANCE_KEY {
            let Some(value) = &entry.value else { return Ok(None) };
            let prov = serde_json::from_str(value)
                .map_err(|e| Error::format(path, format!("bad `{PROVENANCE_KEY}` metadata: {e}")))?;
            return Ok(Some(prov));
        }
    }
    Ok(None)
}

thread_local! {
    /// Depth of [`contain_panics`] calls on this thread; the panic hook is silent above 0.
    static CONTAINED: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// Runs a reader of an untrusted file, turning a panic inside the Arrow, Parquet or CSV
/// libraries (some corrupt files trip their internal assertions, e.g. a bit shift
/// overflow in Parquet's RLE decoder) into an [`Error::Format`] naming `path`. The panic
/// message is not printed: the error line says what happened.
pub fn contain_panics<T>(path: &Path, read: impl FnOnce() -> Result<T>) -> Result<T> {
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if CONTAINED.with(|c| c.get()) == 0 {
                previous(info);
            }
        }));
    });
    CONTAINED.with(|c| c.set(c.get() + 1));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(read));
    CONTAINED.with(|c| c.set(c.get() - 1));
    result.unwrap_or_else(|payload| {
        let why = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".into());
        Err(Error::format(path, format!("corrupt file: the reader failed ({})", why.replace('\n', " "))))
    })
}
