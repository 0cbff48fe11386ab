//! The fluid-only stage writes `fields` with provenance, and on divergence writes no
//! `fields` but the last good state, never NaN.

use shared::tables::FieldsTable;

fn scene(extra: &str) -> shared::Scene {
    let text = format!(
        "[box]\nside = 4.0\n[force]\ncutoff = 1.5\n[time]\ndt = 1e-3\nsteps = 40\n[record]\nstart = 0\nevery = 20\n\
         [fluid]\nnodes = 16\nviscosity = 2.0\nflow = \"taylor_green\"\n{extra}"
    );
    shared::Scene::from_toml_str(&text, "test.toml").unwrap()
}

#[test]
fn writes_fields_with_provenance() {
    let dir = tempfile::tempdir().unwrap();
    let summary = lbm::stage::run(&scene("flow_velocity = 2.0\n"), dir.path()).unwrap();
    assert!(summary.contains("40 lattice steps"), "{summary}");
    let path = shared::stage::table_path(dir.path(), "fields");
    let t: FieldsTable = shared::io::read_table(&path).unwrap();
    assert_eq!(t.step.len(), 3 * 16 * 16, "steps 0, 20, 40");
    assert!(t.ux.iter().chain(&t.sxy).all(|v| v.is_finite()));
    assert!(t.ux.iter().any(|v| v.abs() > 0.1));
    let prov = shared::io::read_provenance(&path).unwrap().unwrap();
    assert_eq!(prov.stage, lbm::stage::NAME);
}

#[test]
fn divergence_writes_last_good_state_not_fields() {
    let dir = tempfile::tempdir().unwrap();
    // u_lb = U dt/dx = 80 · 1e-3 / 0.25 = 0.32: Mach 0.55 above the limit 0.3.
    let err = lbm::stage::run(&scene("flow_velocity = 80.0\n"), dir.path()).unwrap_err();
    assert!(matches!(err, lbm::Error::Unstable { .. }), "{err}");
    assert!(!shared::stage::table_path(dir.path(), "fields").exists());
    let last: FieldsTable =
        shared::io::read_table(&shared::stage::table_path(dir.path(), lbm::stage::LAST_GOOD)).unwrap();
    assert_eq!(last.rho.len(), 16 * 16);
    assert!(last.rho.iter().chain(&last.ux).all(|v| v.is_finite()));
}
