//! The memory budget: what an input implies, checked before anything is allocated.
//!
//! A few bytes of input can ask for any amount of memory: a node id of 4·10⁹ in an edge
//! list, a particle count or a lattice size in a scene. Each stage estimates the bytes
//! its input implies and calls [`check`] before it allocates; an input over the limit
//! stops with one line naming the input, the estimate and the limit. The estimates are
//! upper bounds within a factor of about two, measured as peak resident memory.
//!
//! The limit is, in order: `--max-memory` where a binary has it ([`set_limit`]), the
//! environment variable `ACTIVEFORCE_MAX_MEMORY`, or half the machine's memory
//! (`MemTotal` in `/proc/meminfo`; 8 GB where that cannot be read). Sizes are bytes
//! with an optional suffix: K, M, G, T (powers of 1000) or KiB, MiB, GiB, TiB (powers
//! of 1024).

use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};
use crate::scene::Scene;

/// The environment variable that sets the limit.
pub const ENV: &str = "ACTIVEFORCE_MAX_MEMORY";

/// The limit set by a flag (0: none).
static FLAG: AtomicU64 = AtomicU64::new(0);

/// Sets the limit for this process, overriding [`ENV`] (a binary's `--max-memory`).
pub fn set_limit(bytes: u64) {
    FLAG.store(bytes.max(1), Ordering::Relaxed);
}

/// The limit in force and where it comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    /// Bytes.
    pub bytes: u64,
    /// Where it comes from, as a phrase: `set by --max-memory`, `set by
    /// ACTIVEFORCE_MAX_MEMORY` or `of half the machine's memory`.
    pub source: &'static str,
}

/// The limit in force; an unreadable `ACTIVEFORCE_MAX_MEMORY` is an error.
pub fn limit() -> Result<Limit> {
    let flag = FLAG.load(Ordering::Relaxed);
    if flag > 0 {
        return Ok(Limit { bytes: flag, source: "set by --max-memory" });
    }
    if let Ok(text) = std::env::var(ENV) {
        let bytes = parse_size(&text).map_err(|why| Error::Memory { message: format!("{ENV} = {text:?}: {why}") })?;
        return Ok(Limit { bytes, source: "set by ACTIVEFORCE_MAX_MEMORY" });
    }
    Ok(Limit { bytes: machine_memory().unwrap_or(16_000_000_000) / 2, source: "of half the machine's memory" })
}

/// Parses a size: a non-negative number of bytes with an optional unit suffix.
pub fn parse_size(text: &str) -> std::result::Result<u64, String> {
    let t = text.trim();
    let split = t.find(|c: char| c.is_ascii_alphabetic()).unwrap_or(t.len());
    let (number, unit) = (t[..split].trim(), t[split..].trim());
    let scale: f64 = match unit.to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "k" | "kb" => 1e3,
        "m" | "mb" => 1e6,
        "g" | "gb" => 1e9,
        "t" | "tb" => 1e12,
        "kib" => 1024.0,
        "mib" => 1024f64.powi(2),
        "gib" => 1024f64.powi(3),
        "tib" => 1024f64.powi(4),
        _ => return Err(format!("unknown unit `{unit}`: use bytes or K, M, G, T (KiB, MiB, GiB, TiB)")),
    };
    let value: f64 = number.parse().map_err(|_| format!("`{number}` is not a number of bytes"))?;
    let bytes = value * scale;
    if !(bytes.is_finite() && bytes >= 1.0 && bytes < u64::MAX as f64) {
        return Err("must be a size of at least 1 byte".into());
    }
    Ok(bytes as u64)
}

/// `MemTotal` from `/proc/meminfo`, in bytes.
fn machine_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kb.checked_mul(1024)
}

/// A byte count for people: three significant digits and a decimal unit.
pub fn human(bytes: f64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut v = bytes.max(0.0);
    let mut u = 0;
    while v >= 999.5 && u + 1 < units.len() {
        v /= 1000.0;
        u += 1;
    }
    let digits = if v >= 99.5 || u == 0 {
        0
    } else if v >= 9.95 {
        1
    } else {
        2
    };
    format!("{v:.digits$} {}", units[u])
}

/// Checks an estimate of `bytes` against the limit. Over it, the error is
/// `describe(size)`, where `size` reads `≈ 160 GB, over the 12.0 GB limit set by …`.
pub fn check(bytes: f64, describe: impl FnOnce(&str) -> String) -> Result<()> {
    let limit = limit()?;
    if bytes.is_finite() && bytes <= limit.bytes as f64 {
        return Ok(());
    }
    let size = format!("≈ {}, over the {} limit {}", human(bytes), human(limit.bytes as f64), limit.source);
    Err(Error::Memory { message: describe(&size) })
}

/// Bytes per particle of simulation state (positions, velocities, forces, cells, noise).
const PARTICLE_STATE: f64 = 256.0;
/// Bytes per lattice node: two sets of nine populations in f64 plus the moments.
const LATTICE_NODE: f64 = 208.0;
/// Bytes per recorded row, kept as columns and once more as Arrow arrays on writing.
const PARTICLE_ROW: f64 = 2.0 * 168.0;
const PAIR_ROW: f64 = 2.0 * 32.0;
const EDGE_ROW: f64 = 2.0 * 48.0;
const FIELD_ROW: f64 = 2.0 * 64.0;

/// What a scene implies: `(scene key that scales it, what it sizes, bytes)` per part,
/// largest first; the recorded tables scale with `particles.count` times the recorded
/// steps (and the density times the cutoff's area for pairs and edges). The parts are summed, an upper bound on any one stage's peak.
pub fn scene_estimate(scene: &Scene) -> Vec<(&'static str, &'static str, f64)> {
    let n = scene.particles.count as f64;
    let recorded = recorded_count(scene) as f64;
    let area = scene.domain.side * scene.domain.side;
    let density = n / area;
    // Neighbours per particle within a radius r, counted once per pair.
    let half_disc = |r: f64| density * std::f64::consts::PI * r * r / 2.0;
    let mut parts = vec![
        ("particles.count", "particle state", n * PARTICLE_STATE),
        ("particles.count", "recorded particles", n * recorded * PARTICLE_ROW),
        ("particles.count", "recorded pairs", n * recorded * half_disc(scene.force.cutoff) * PAIR_ROW),
        ("particles.count", "recorded edges", n * recorded * half_disc(scene.force.cutoff) * EDGE_ROW),
    ];
    if let Some(fluid) = &scene.fluid {
        let nodes = fluid.nodes as f64 * fluid.nodes as f64;
        parts.push(("fluid.nodes", "lattice", nodes * LATTICE_NODE));
        if scene.record.fields {
            parts.push(("fluid.nodes", "recorded fields", nodes * recorded * FIELD_ROW));
        }
    }
    parts.sort_by(|a, b| b.2.total_cmp(&a.2));
    parts
}

/// Recorded steps of the scene, counted without iterating.
fn recorded_count(scene: &Scene) -> u64 {
    let (start, steps, every) = (scene.record.start, scene.time.steps, scene.record.every.max(1));
    if start > steps { 0 } else { (steps - start) / every + 1 }
}

/// Checks the scene's estimate against the limit; `origin` names the scene file.
pub fn check_scene(scene: &Scene, origin: &str) -> Result<()> {
    let parts = scene_estimate(scene);
    let recorded = recorded_count(scene);
    let total: f64 = parts.iter().map(|p| p.2).sum();
    check(total, |size| {
        let (key, _, _) = parts[0];
        let value = match key {
            "fluid.nodes" => scene.fluid.as_ref().map_or(0, |f| f.nodes),
            _ => scene.particles.count,
        };
        let largest: Vec<String> = parts.iter().take(2).map(|(_, what, b)| format!("{what} {}", human(*b))).collect();
        format!(
            "{origin}: {key} = {value} implies {size}; largest parts: {} ({recorded} recorded steps); lower it, or \
             set --max-memory or {ENV}",
            largest.join(", ")
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_units_and_reject_nonsense() {
        assert_eq!(parse_size("12G"), Ok(12_000_000_000));
        assert_eq!(parse_size("1.5 GiB"), Ok(1_610_612_736));
        assert_eq!(parse_size("4096"), Ok(4096));
        assert_eq!(parse_size(" 500mb "), Ok(500_000_000));
        for bad in ["", "abc", "-1G", "0", "12Q", "inf", "NaN"] {
            assert!(parse_size(bad).is_err(), "{bad:?} parsed");
        }
    }

    #[test]
    fn human_sizes_have_three_digits() {
        assert_eq!(human(160e9), "160 GB");
        assert_eq!(human(1.234e6), "1.23 MB");
        assert_eq!(human(12.0), "12 B");
        assert_eq!(human(99_960.0), "100 kB");
    }

    #[test]
    fn the_default_scene_fits_and_a_huge_count_does_not() {
        set_limit(12_000_000_000);
        let mut scene = Scene::embedded_default();
        check_scene(&scene, "paper.toml").unwrap();
        scene.particles.count = 4_000_000_000;
        let e = check_scene(&scene, "big.toml").unwrap_err().to_string();
        assert!(e.starts_with("big.toml: particles.count = 4000000000 implies ≈ "), "{e}");
        assert!(e.contains(", over the 12.0 GB limit set by --max-memory; largest parts: "), "{e}");
        assert!(!e.contains('\n'));
    }
}
