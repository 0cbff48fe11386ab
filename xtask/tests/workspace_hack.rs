//! crates/workspace-hack must list every external dev-dependency of the workspace's
//! members, or `cargo test --workspace` and `cargo xtask` resolve different features and
//! each rebuilds what the other built.

use std::collections::BTreeSet;

/// The dependency names of `[section]` in a Cargo.toml (`name = …` or `name.workspace = …`).
fn names(text: &str, section: &str) -> BTreeSet<String> {
    let mut inside = false;
    let mut out = BTreeSet::new();
    for line in text.lines().map(str::trim) {
        if line.starts_with('[') {
            inside = line == format!("[{section}]");
        } else if inside && !line.is_empty() && !line.starts_with('#') {
            let key = line.split(['=', '.']).next().unwrap().trim();
            out.insert(key.to_string());
        }
    }
    out
}

#[test]
fn the_hack_lists_every_external_dev_dependency() {
    let root = xtask::workspace_root();
    let mut members = vec![root.join("xtask"), root.join("tests")];
    for e in std::fs::read_dir(root.join("crates")).unwrap() {
        members.push(e.unwrap().path());
    }
    let local: BTreeSet<String> =
        ["shared", "lbm", "particles", "graph", "egnn", "topology", "analysis", "pinn", "xtask"]
            .iter()
            .map(|s| s.to_string())
            .collect();
    let mut dev = BTreeSet::new();
    for m in &members {
        let text = std::fs::read_to_string(m.join("Cargo.toml")).unwrap();
        dev.extend(names(&text, "dev-dependencies").into_iter().filter(|n| !local.contains(n)));
    }
    let hack = names(&std::fs::read_to_string(root.join("crates/workspace-hack/Cargo.toml")).unwrap(), "dependencies");
    assert!(!dev.is_empty());
    assert_eq!(
        dev, hack,
        "crates/workspace-hack/Cargo.toml [dependencies] must equal the members' external dev-dependencies"
    );
}
