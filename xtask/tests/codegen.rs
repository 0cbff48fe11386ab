//! `docs/schema.md` matches the table definitions (the same check as
//! `cargo xtask codegen --check`, run inside `cargo test --workspace`).

#[test]
fn schema_doc_is_up_to_date() {
    let path = xtask::workspace_root().join("docs/schema.md");
    let current = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        current == xtask::codegen::schema_markdown(),
        "{} is out of date: run `cargo xtask codegen`",
        path.display()
    );
}
