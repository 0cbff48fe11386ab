//! Every Parquet table of model.md §4, defined once.
//!
//! Each table is a struct of column vectors (struct-of-arrays, one row per index) with
//! its column names as associated constants, its Arrow schema, and typed conversion to
//! and from Arrow record batches. Conversion errors name the table and the column;
//! nothing here panics on bad input.
//!
//! Nullable float columns (marked in the schema) store NaN as null: "not known".

mod column;
mod defs;

pub use column::ColumnType;
pub use defs::*;

use std::path::Path;

use arrow::datatypes::SchemaRef;
use arrow::record_batch::RecordBatch;

use crate::error::Result;

/// A table kind: schema plus typed columns.
pub trait Table: Sized + Default + Clone {
    /// File stem and table name, e.g. `particles`.
    const NAME: &'static str;
    /// The table's doc comment.
    const DOC: &'static str;
    /// Each column's doc comment, in schema order.
    const COLUMN_DOCS: &'static [&'static str];
    /// The Arrow schema (column order as written).
    fn schema() -> SchemaRef;
    /// Number of rows. Errors if columns differ in length.
    fn checked_len(&self) -> std::result::Result<usize, String>;
    /// Number of rows (of the first column).
    fn len(&self) -> usize;
    /// True when the table has no rows.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Converts to one Arrow record batch; `path` is only used in the error.
    fn to_batch(&self, path: &Path) -> Result<RecordBatch>;
    /// Converts one Arrow record batch, checking names, types and nullability.
    fn from_batch(batch: &RecordBatch, path: &Path) -> Result<Self>;
    /// Appends the rows of `other`.
    fn append(&mut self, other: Self);
    /// Moves rows `at..` into a new table, keeping `..at` (as `Vec::split_off`; panics
    /// if `at` exceeds the length).
    fn split_off(&mut self, at: usize) -> Self;
    /// A table of row `k` alone (panics if `k` is out of range).
    fn row(&self, k: usize) -> Self
    where
        Self: Clone,
    {
        let mut rest = self.clone().split_off(k);
        rest.split_off(1);
        rest
    }
}

/// Defines a table struct, its column constants, schema and Arrow conversion.
macro_rules! table {
    (
        $(#[doc = $tdoc:literal])*
        $name:ident, $table:literal, $cols:ident {
            $( $(#[doc = $fdoc:literal])* $konst:ident $field:ident : $ty:ty $(| $nullable:ident)? ),* $(,)?
        }
    ) => {
        $(#[doc = $tdoc])*
        #[derive(Debug, Clone, Default, PartialEq)]
        pub struct $name {
            $( $(#[doc = $fdoc])* pub $field: Vec<$ty>, )*
        }

        /// Column names of this table, in schema order.
        pub const $cols: &[&str] = &[$(stringify!($field)),*];

        #[allow(missing_docs)]
        impl $name {
            $( pub const $konst: &'static str = stringify!($field); )*
        }

        impl $crate::tables::Table for $name {
            const NAME: &'static str = $table;
            const DOC: &'static str = concat!($($tdoc, "\n"),*);
            const COLUMN_DOCS: &'static [&'static str] = &[$( concat!($($fdoc),*) ),*];

            fn schema() -> arrow::datatypes::SchemaRef {
                use $crate::tables::ColumnType;
                std::sync::Arc::new(arrow::datatypes::Schema::new(vec![
                    $( arrow::datatypes::Field::new(
                        stringify!($field),
                        <$ty as ColumnType>::data_type(),
                        table!(@nullable $($nullable)?),
                    ), )*
                ]))
            }

            fn checked_len(&self) -> std::result::Result<usize, String> {
                let lens = [$( (stringify!($field), self.$field.len()) ),*];
                let n = lens[0].1;
                for (col, len) in lens {
                    if len != n {
                        return Err(format!("column `{col}` has {len} rows, the first column {n}"));
                    }
                }
                Ok(n)
            }

            fn len(&self) -> usize {
                [$( self.$field.len() ),*][0]
            }

            fn to_batch(&self, path: &std::path::Path) -> $crate::Result<arrow::record_batch::RecordBatch> {
                use $crate::tables::ColumnType;
                self.checked_len().map_err(|message| $crate::Error::BadTable {
                    path: path.to_path_buf(), table: $table, message,
                })?;
                let columns: Vec<arrow::array::ArrayRef> = vec![
                    $( <$ty as ColumnType>::to_array(&self.$field, table!(@nullable $($nullable)?)), )*
                ];
                arrow::record_batch::RecordBatch::try_new(Self::schema(), columns)
                    .map_err(|e| $crate::Error::format(path, e))
            }

            fn from_batch(batch: &arrow::record_batch::RecordBatch, path: &std::path::Path) -> $crate::Result<Self> {
                use $crate::tables::ColumnType;
                let schema = batch.schema();
                Ok(Self { $(
                    $field: {
                        let col = stringify!($field);
                        let idx = schema.index_of(col).map_err(|_| $crate::Error::MissingColumn {
                            path: path.to_path_buf(), table: $table, column: col.to_string(),
                        })?;
                        <$ty as ColumnType>::from_array(batch.column(idx).as_ref(), table!(@nullable $($nullable)?))
                            .map_err(|problem| $crate::Error::BadColumn {
                                path: path.to_path_buf(), table: $table, column: col.to_string(), problem,
                            })?
                    },
                )* })
            }

            fn append(&mut self, other: Self) {
                $( self.$field.extend(other.$field); )*
            }

            fn split_off(&mut self, at: usize) -> Self {
                Self { $( $field: self.$field.split_off(at), )* }
            }
        }
    };
    (@nullable nullable) => { true };
    (@nullable) => { false };
}
pub(crate) use table;
