//! The command-line convention of every activeforce binary: `--scene FILE` (default: the
//! embedded paper scene) and `--out DIR` (default: `out/<scene name>`, where
//! `cargo xtask pipeline` writes), `--version`, enumerations as clap value enums, progress
//! bars on stderr, and one `error: …` line naming every cause once with a non-zero exit
//! code.

use std::fmt::Display;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::Scene;

/// `--scene` and `--out`, flattened into each binary's arguments.
#[derive(Debug, Clone, clap::Args)]
pub struct SceneArgs {
    /// Scene file (default: the embedded paper scene, data/scenes/paper.toml).
    #[arg(long, global = true)]
    pub scene: Option<PathBuf>,
    /// Run directory (default: out/<scene name>, as `cargo xtask pipeline` uses).
    #[arg(long, global = true)]
    pub out: Option<PathBuf>,
    /// Memory limit, e.g. `8G` (default: ACTIVEFORCE_MAX_MEMORY, else half the machine's).
    #[arg(long, global = true, value_parser = crate::budget::parse_size)]
    pub max_memory: Option<u64>,
}

impl SceneArgs {
    /// The scene and the run directory these arguments name. Sets the memory limit and
    /// refuses a scene whose estimate exceeds it ([`crate::budget::check_scene`]).
    pub fn resolve(&self) -> crate::Result<(Scene, PathBuf)> {
        if let Some(bytes) = self.max_memory {
            crate::budget::set_limit(bytes);
        }
        let scene = load_scene(self.scene.as_deref())?;
        let out = self.out.clone().unwrap_or_else(|| default_out(&scene));
        Ok((scene, out))
    }
}

/// The scene at `path` (the embedded default when `None`), refused when its memory
/// estimate exceeds the limit ([`crate::budget::check_scene`]).
pub fn load_scene(path: Option<&Path>) -> crate::Result<Scene> {
    let scene = Scene::load_or_default(path)?;
    let origin = path.map_or("<embedded paper.toml>".into(), |p| p.display().to_string());
    crate::budget::check_scene(&scene, &origin)?;
    Ok(scene)
}

/// A duration for people: `0.4 s`, `42 s`, `3 min 40 s`, `5 h 40 min` (rounded to the
/// unit shown).
pub fn duration(seconds: f64) -> String {
    if !seconds.is_finite() {
        return format!("{seconds} s");
    }
    if seconds < 9.95 {
        return format!("{:.1} s", seconds.max(0.0));
    }
    let s = seconds.max(0.0).round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {} s", s / 60, s % 60),
        _ => {
            let m = (s + 30) / 60;
            format!("{} h {} min", m / 60, m % 60)
        }
    }
}

/// `out/<scene name>`: the run directory of a scene when none is given.
pub fn default_out(scene: &Scene) -> PathBuf {
    Path::new("out").join(&scene.name)
}

/// Runs a binary's body: prints what it returns (unless empty) on stdout and exits 0, or
/// prints [`error_line`] on stderr and exits 1.
pub fn main<T: Display>(body: impl FnOnce() -> anyhow::Result<T>) -> ExitCode {
    match body() {
        Ok(value) => {
            let text = value.to_string();
            if !text.is_empty() {
                println!("{text}");
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {}", error_line(&e));
            ExitCode::FAILURE
        }
    }
}

/// An error and its causes on one line, joined by `: `, each cause once (a cause whose
/// text already appears, because an outer error prints its source, is not repeated).
pub fn error_line(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain().map(|c| c.to_string().replace('\n', " ")) {
        if !line.contains(cause.trim()) {
            if !line.is_empty() {
                line.push_str(": ");
            }
            line.push_str(cause.trim());
        }
    }
    line
}

/// A progress bar on stderr over `len` items, labelled `what`, with elapsed time and ETA;
/// hidden when stderr is not a terminal.
pub fn progress(what: &str, len: u64) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} [{elapsed} < {eta}]")
        .expect("a valid template")
        .progress_chars("=> ");
    bar.set_style(style);
    bar.set_message(what.to_string());
    bar
}

#[cfg(test)]
mod tests {

    #[test]
    fn durations_read_in_the_largest_units() {
        assert_eq!(duration(0.44), "0.4 s");
        assert_eq!(duration(9.4), "9.4 s");
        assert_eq!(duration(59.4), "59 s");
        assert_eq!(duration(220.0), "3 min 40 s");
        assert_eq!(duration(20_400.0), "5 h 40 min");
        assert_eq!(duration(3599.6), "1 h 0 min");
    }

    use super::*;

    #[test]
    fn an_error_line_names_each_cause_once() {
        let inner = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = anyhow::Error::new(inner).context("reading a.csv: no such file").context("stage graph");
        assert_eq!(error_line(&e), "stage graph: reading a.csv: no such file");
        let e = anyhow::anyhow!("line one\nline two").context("outer");
        assert_eq!(error_line(&e), "outer: line one line two");
    }

    #[test]
    fn the_default_run_directory_is_out_and_the_scene_name() {
        let args = SceneArgs { scene: None, out: None, max_memory: None };
        let (scene, out) = args.resolve().unwrap();
        assert_eq!(out, Path::new("out").join(&scene.name));
        let args = SceneArgs { scene: Some("/nonexistent/scene.toml".into()), out: None, max_memory: None };
        assert!(args.resolve().unwrap_err().to_string().contains("/nonexistent/scene.toml"));
    }

    #[test]
    fn a_scene_implying_too_much_memory_is_refused_naming_the_key() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("huge.toml");
        let text = "name = \"huge\"\n[box]\nside = 63245.5532\n[particles]\ncount = 4000000000\n";
        std::fs::write(&path, text).unwrap();
        let args = SceneArgs { scene: Some(path.clone()), out: None, max_memory: Some(12_000_000_000) };
        let e = args.resolve().unwrap_err().to_string();
        let head = format!("{}: particles.count = 4000000000 implies ≈ ", path.display());
        assert!(e.starts_with(&head) && e.contains("over the 12.0 GB limit set by --max-memory"), "{e}");
        assert!(e.contains("largest parts: recorded "), "{e}");
    }
}
