//! `cargo xtask ci`: what a reviewer runs before merging. Each step runs to completion
//! and the first failure stops the run with its name.

use std::process::Command;

use anyhow::{Context, Result, bail};

fn step(name: &str, program: &str, args: &[&str], env: &[(&str, &str)]) -> Result<()> {
    eprintln!("==> {name}: {program} {}", args.join(" "));
    let started = std::time::Instant::now();
    let status = Command::new(program)
        .args(args)
        .envs(env.iter().copied())
        .current_dir(crate::workspace_root())
        .status()
        .with_context(|| format!("starting `{program}`"))?;
    if !status.success() {
        bail!("step `{name}` failed ({status})");
    }
    eprintln!("    {name} ok in {:.1} s", started.elapsed().as_secs_f64());
    Ok(())
}

/// Runs fmt, clippy, tests, docs and the codegen check.
pub fn run() -> Result<()> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    step("fmt", &cargo, &["fmt", "--all", "--", "--check"], &[])?;
    step("clippy", &cargo, &["clippy", "--workspace", "--all-targets", "--", "-D", "warnings"], &[])?;
    step("test", &cargo, &["test", "--workspace"], &[])?;
    step("doc", &cargo, &["doc", "--workspace", "--no-deps"], &[("RUSTDOCFLAGS", "-D warnings")])?;
    crate::codegen::run(true)
}
