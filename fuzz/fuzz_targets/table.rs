//! The schema-checked table reader and the provenance footer. The first byte picks the
//! table kind; the rest is the Parquet file.
#![no_main]

use activeforce_fuzz::{init, one_line, scratch};
use libfuzzer_sys::fuzz_target;
use shared::io::{read_provenance, read_table};
use shared::tables::*;

fn read<T: shared::Table>(path: &std::path::Path) {
    if let Err(e) = read_table::<T>(path) {
        one_line(&e);
    }
}

fuzz_target!(|data: &[u8]| {
    init();
    let Some((&select, file)) = data.split_first() else { return };
    let path = scratch("table.parquet", file);
    if let Err(e) = read_provenance(&path) {
        one_line(&e);
    }
    match select % 11 {
        0 => read::<ParticlesTable>(&path),
        1 => read::<PairsTable>(&path),
        2 => read::<FieldsTable>(&path),
        3 => read::<EdgesTable>(&path),
        4 => read::<PairPredictionsTable>(&path),
        5 => read::<ParticlePredictionsTable>(&path),
        6 => read::<PersistenceTable>(&path),
        7 => read::<DescriptorsTable>(&path),
        8 => read::<NodeMetricsTable>(&path),
        9 => read::<EdgeMetricsTable>(&path),
        _ => read::<MetricsTable>(&path),
    }
});
