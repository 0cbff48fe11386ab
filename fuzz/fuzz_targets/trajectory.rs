//! The trajectory import. The first byte picks the format (CSV, Parquet, GSD, LAMMPS
//! dump); the rest is the file. An imported position lies in the box.
#![no_main]

use activeforce_fuzz::{init, one_line, scratch};
use libfuzzer_sys::fuzz_target;

const SIDE: f64 = 10.0;

fuzz_target!(|data: &[u8]| {
    init();
    let Some((&select, file)) = data.split_first() else { return };
    let name = ["run.csv", "run.parquet", "run.gsd", "run.lammpstrj"][select as usize % 4];
    match shared::import::import_trajectory(&scratch(name, file), SIDE) {
        Err(e) => one_line(&e),
        Ok((table, report)) => {
            assert_eq!(report.rows, table.step.len());
            for (&x, &y) in table.x.iter().zip(&table.y) {
                assert!((0.0..SIDE).contains(&x) && (0.0..SIDE).contains(&y), "({x}, {y}) outside the box");
            }
        }
    }
});
