//! Scene parsing and validation: every kind of error names its key, and every shipped
//! scene validates.

use shared::Scene;

fn err(text: &str) -> String {
    Scene::from_toml_str(text, "s.toml").unwrap_err().to_string()
}

#[test]
fn unknown_key_is_named() {
    let e = err("[fluid]\nnodes = 20\ntua = 0.8\n");
    assert!(e.contains("tua") && e.contains("s.toml:3"), "{e}");
}

#[test]
fn unknown_section_is_named() {
    let e = err("[fluidd]\nnodes = 20\n");
    assert!(e.contains("fluidd"), "{e}");
}

#[test]
fn wrong_type_names_the_key() {
    let e = err("[time]\ndt = \"small\"\n");
    assert!(e.contains("dt") && e.contains("s.toml:2"), "{e}");
}

#[test]
fn malformed_toml_gives_line() {
    let e = err("[time\ndt = 1\n");
    assert!(e.contains("s.toml:1"), "{e}");
}

#[test]
fn out_of_range_names_key_value_and_limit() {
    let e = err("[time]\ndt = -1.0\n");
    assert!(e.contains("time.dt") && e.contains("-1") && e.contains("> 0"), "{e}");
    let e = err("[box]\nside = 5.0\n[force]\ncutoff = 3.0\n");
    assert!(e.contains("force.cutoff") && e.contains("2.5"), "{e}");
    let e = err("[learning]\ntrain_fraction = 1.5\n");
    assert!(e.contains("learning.train_fraction"), "{e}");
}

#[test]
fn tau_at_or_below_one_half_is_rejected() {
    // ν = 0 is refused by its range check; a positive ν so small that 3ν·dt/dx² is
    // below the resolution of ½ in f64 gives τ == ½ exactly, which must be refused.
    let e = err("[fluid]\nviscosity = 1e-300\n");
    assert!(e.contains("tau") && e.contains("1/2"), "{e}");
}

#[test]
fn errors_are_one_line() {
    for text in ["[time\n", "[fluid]\ntua = 1\n", "[time]\ndt = -1.0\n"] {
        assert!(!err(text).contains('\n'), "{}", err(text));
    }
}

#[test]
fn empty_scene_is_the_defaults() {
    let s = Scene::from_toml_str("", "empty").unwrap();
    assert_eq!(s, Scene::default());
    assert!(s.fluid.is_none(), "no [fluid] table, no fluid");
}

#[test]
fn shipped_scenes_validate() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/scenes");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert!(n >= 3, "paper, tiny and large are shipped");
    let paper = Scene::embedded_default();
    assert_eq!(paper.particles.count, 100);
    assert!((paper.particles.count as f64 / paper.domain.side.powi(2) - 1.0).abs() < 0.05, "density ~1");
    assert_eq!(paper.force.cutoff, 3.0);
    let large = Scene::load(format!("{dir}/large.toml")).unwrap();
    assert!(large.particles.count >= 100_000);
}

#[test]
fn canonical_toml_round_trips_and_hash_is_stable() {
    let s = Scene::embedded_default();
    let back = Scene::from_toml_str(&s.to_toml(), "canonical").unwrap();
    assert_eq!(back, s);
    assert_eq!(back.hash(), s.hash());
    let mut t = s.clone();
    t.seed += 1;
    assert_ne!(t.hash(), s.hash());
}
