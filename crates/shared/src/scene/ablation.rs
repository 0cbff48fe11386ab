//! `[ablation]`: the conditions × seeds × strengths study of model.md §8.
//!
//! `cargo xtask ablation` expands these keys into one training run per (condition,
//! strength, seed): the full model (the scene's `topology.loss`) at every `lambdas`
//! value, the full model with each other form of `forms` at every non-zero λ, the EGNN
//! alone, the EGNN with the refinement network and no structural term, and the
//! refinement with each alternative structural penalty at every strength of its list,
//! all with the same seeds `seed`, `seed + 1`, …, `seed + seeds − 1`. Every run
//! fine-tunes the same per-seed converged EGNN. With the defaults that is
//! 5 × 5 + 2 × 4 × 5 + 5 + 5 + 3 × 2 × 5 = 105 runs.

use std::fmt::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::topology::LossForm;
use crate::error::{Error, Result};

/// Seeds and sweeps of the ablation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AblationConfig {
    /// Number of training seeds per condition. Default 5.
    pub seeds: usize,
    /// λ_topo values swept for the full model. A fixed `learning.lambda_topo` must be
    /// among them (the full model there is the reference of the paired tests); with
    /// `"auto"` the reference is, per seed, the λ of lowest validation data MSE. Default
    /// [0, 0.01, 0.05, 0.1, 0.5].
    pub lambdas: Vec<f64>,
    /// Topological-loss forms compared; those other than `topology.loss` become the
    /// conditions `paper`, `prior`, `match` at every non-zero λ of `lambdas`. Default all
    /// three.
    pub forms: Vec<LossForm>,
    /// Strengths of the L1 penalty on the predicted edge weights, condition (iii).
    /// Default [0.01, 0.1]: a decade either side of the default λ_topo = 0.05.
    /// An empty list leaves the condition out.
    pub l1_strengths: Vec<f64>,
    /// Strengths of the expected-L0 penalty of the hard-concrete edge gates,
    /// condition (iv). Default [0.01, 0.1]. An empty list leaves the condition out.
    pub l0_strengths: Vec<f64>,
    /// Strengths of the soft modularity penalty (with its collapse regulariser),
    /// condition (v). Default [0.01, 0.1]. An empty list leaves the condition out.
    pub modularity_strengths: Vec<f64>,
}

impl Default for AblationConfig {
    fn default() -> Self {
        Self {
            seeds: 5,
            lambdas: vec![0.0, 0.01, 0.05, 0.1, 0.5],
            forms: LossForm::ALL.to_vec(),
            l1_strengths: vec![0.01, 0.1],
            l0_strengths: vec![0.01, 0.1],
            modularity_strengths: vec![0.01, 0.1],
        }
    }
}

/// Checks one sweep list: finite values, `> 0` unless `zero_ok`, no value twice.
fn check_list(key: &str, values: &[f64], zero_ok: bool) -> Result<()> {
    for (k, v) in values.iter().enumerate() {
        let ok = v.is_finite() && if zero_ok { *v >= 0.0 } else { *v > 0.0 };
        if !ok {
            let limit = if zero_ok { "must be finite and >= 0" } else { "must be finite and > 0" };
            return Err(Error::invalid(format!("ablation.{key}[{k}]"), v, limit));
        }
        if let Some(first) = values[..k].iter().position(|w| w == v) {
            return Err(Error::invalid(
                format!("ablation.{key}[{k}]"),
                v,
                format!("repeats ablation.{key}[{first}] (each value is one set of runs)"),
            ));
        }
    }
    Ok(())
}

impl AblationConfig {
    /// Checks seeds, epochs and every sweep list.
    pub fn validate(&self) -> Result<()> {
        if self.seeds == 0 {
            return Err(Error::invalid("ablation.seeds", self.seeds, "must be >= 1"));
        }
        check_list("lambdas", &self.lambdas, true)?;
        // A zero-strength penalty is condition (ii) again.
        check_list("l1_strengths", &self.l1_strengths, false)?;
        check_list("l0_strengths", &self.l0_strengths, false)?;
        check_list("modularity_strengths", &self.modularity_strengths, false)?;
        Ok(())
    }
}

/// One ablation condition of model.md §8.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Condition {
    /// EGNN + refinement + persistent-homology term, swept over `lambdas` (λ_topo).
    Full,
    /// (i) the EGNN alone.
    Egnn,
    /// (ii) EGNN + refinement without a structural term.
    Refine,
    /// (iii) refinement + L1 penalty on the edge weights, over `l1_strengths`.
    L1,
    /// (iv) refinement + hard-concrete L0 edge gates, over `l0_strengths`.
    L0,
    /// (v) refinement + soft modularity penalty, over `modularity_strengths`.
    Modularity,
    /// The full model with the study's form of L_topo (when it is not the scene's).
    Paper,
    /// The full model with the `prior` form (when it is not the scene's).
    Prior,
    /// The full model with the `match` form (when it is not the scene's).
    Match,
}

impl Condition {
    /// Every condition, in manifest and report order.
    pub const ALL: [Condition; 9] = [
        Condition::Full,
        Condition::Paper,
        Condition::Prior,
        Condition::Match,
        Condition::Egnn,
        Condition::Refine,
        Condition::L1,
        Condition::L0,
        Condition::Modularity,
    ];

    /// The name used in manifests, directories and the `metrics` table.
    pub fn name(self) -> &'static str {
        match self {
            Condition::Full => "full",
            Condition::Egnn => "egnn",
            Condition::Refine => "refine",
            Condition::L1 => "l1",
            Condition::L0 => "l0",
            Condition::Modularity => "modularity",
            Condition::Paper => "paper",
            Condition::Prior => "prior",
            Condition::Match => "match",
        }
    }

    /// The topological form of a form condition (`None` for the others; [`Condition::Full`]
    /// takes the scene's).
    pub fn form(self) -> Option<LossForm> {
        match self {
            Condition::Paper => Some(LossForm::Paper),
            Condition::Prior => Some(LossForm::Prior),
            Condition::Match => Some(LossForm::Match),
            _ => None,
        }
    }

    /// The condition called `name`, if any.
    pub fn from_name(name: &str) -> Option<Condition> {
        Condition::ALL.into_iter().find(|c| c.name() == name)
    }
}

impl std::fmt::Display for Condition {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One training run of the ablation: one row of its manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// Row of the manifest (0-based; the Slurm array index).
    pub row: usize,
    /// The condition.
    pub condition: Condition,
    /// λ_topo for [`Condition::Full`] and the form conditions, the penalty strength for L1, L0 and
    /// modularity, 0 for EGNN-only and refinement-only.
    pub lambda: f64,
    /// Training seed (the scene seed + k).
    pub seed: u64,
}

impl RunSpec {
    /// The run's directory under the ablation's output folder,
    /// `condition=<c>/lambda=<λ>/seed=<s>` (λ in Rust's shortest round-trip form, so
    /// distinct values give distinct directories).
    pub fn dir(&self) -> String {
        format!("condition={}/lambda={}/seed={}", self.condition, self.lambda, self.seed)
    }
}

impl AblationConfig {
    /// The strengths swept for `condition` (`[0]` for the two without a term) when the
    /// scene's topological form is `form`.
    pub fn strengths(&self, condition: Condition, form: LossForm) -> Vec<f64> {
        match condition {
            Condition::Full => self.lambdas.clone(),
            Condition::Paper | Condition::Prior | Condition::Match => {
                let own = condition.form().expect("a form condition");
                if own == form || !self.forms.contains(&own) {
                    Vec::new()
                } else {
                    self.lambdas.iter().copied().filter(|&l| l != 0.0).collect()
                }
            }
            Condition::Egnn | Condition::Refine => vec![0.0],
            Condition::L1 => self.l1_strengths.clone(),
            Condition::L0 => self.l0_strengths.clone(),
            Condition::Modularity => self.modularity_strengths.clone(),
        }
    }

    /// Every run: each condition over its strengths, each with the seeds
    /// `base_seed + k` for `k < seeds` (the same seeds for every condition), in the
    /// order condition, strength, seed. `seeds` overrides `self.seeds` (the command's
    /// `--seeds`); it must be ≥ 1 and the seeds must fit in u64. `form` is the scene's
    /// `topology.loss`.
    pub fn runs(&self, base_seed: u64, seeds: usize, form: LossForm) -> Result<Vec<RunSpec>> {
        if seeds == 0 {
            return Err(Error::invalid("ablation.seeds", seeds, "must be >= 1"));
        }
        if base_seed.checked_add(seeds as u64 - 1).is_none() {
            return Err(Error::invalid("seed", base_seed, format!("+ {} seeds overflows u64", seeds)));
        }
        let mut runs = Vec::new();
        for condition in Condition::ALL {
            for lambda in self.strengths(condition, form) {
                // -0.0 would print as "-0" in the directory name.
                let lambda = if lambda == 0.0 { 0.0 } else { lambda };
                for k in 0..seeds as u64 {
                    runs.push(RunSpec { row: runs.len(), condition, lambda, seed: base_seed + k });
                }
            }
        }
        Ok(runs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        AblationConfig::default().validate().unwrap();
    }

    #[test]
    fn default_expansion_has_105_runs() {
        let runs = AblationConfig::default().runs(20261212, 5, LossForm::Match).unwrap();
        assert_eq!(runs.len(), 5 * 5 + 2 * 4 * 5 + 5 + 5 + 3 * 2 * 5);
        assert!(runs.iter().enumerate().all(|(k, r)| r.row == k));
        assert_eq!(runs[0].dir(), "condition=full/lambda=0/seed=20261212");
        assert_eq!(runs[24].dir(), "condition=full/lambda=0.5/seed=20261216");
        assert_eq!(runs[25].dir(), "condition=paper/lambda=0.01/seed=20261212");
        assert!(runs.iter().all(|r| r.condition != Condition::Match));
        assert_eq!(runs[104].dir(), "condition=modularity/lambda=0.1/seed=20261216");
        for c in Condition::ALL {
            assert_eq!(Condition::from_name(c.name()), Some(c));
        }
        assert_eq!(Condition::from_name("L1"), None);
        let e = AblationConfig::default().runs(u64::MAX - 2, 5, LossForm::Match).unwrap_err().to_string();
        assert!(e.contains("overflows"), "{e}");
        assert!(AblationConfig::default().runs(1, 0, LossForm::Match).is_err());
    }

    #[test]
    fn bad_lists_name_the_key() {
        let mut c = AblationConfig { l1_strengths: vec![0.1, 0.0], ..Default::default() };
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("ablation.l1_strengths[1]") && e.contains("> 0"), "{e}");
        c.l1_strengths = vec![0.1];
        c.modularity_strengths = vec![0.2, f64::NAN];
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("ablation.modularity_strengths[1]"), "{e}");
        c.modularity_strengths = vec![];
        c.l0_strengths = vec![0.5, 0.5];
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("ablation.l0_strengths[1]") && e.contains("repeats ablation.l0_strengths[0]"), "{e}");
        c.l0_strengths = vec![0.5];
        c.lambdas = vec![0.0, -0.1];
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("ablation.lambdas[1]") && e.contains(">= 0"), "{e}");
        c.lambdas = vec![0.0];
        c.validate().unwrap();
    }
}

/// Header of an ablation manifest (`manifest.csv`): one [`RunSpec`] a row.
pub const MANIFEST_HEADER: &str = "row,condition,lambda,seed,dir";

/// The manifest of `runs` as CSV text.
pub fn manifest_csv(runs: &[RunSpec]) -> String {
    let mut s = format!("{MANIFEST_HEADER}\n");
    for r in runs {
        let _ = writeln!(s, "{},{},{},{},{}", r.row, r.condition, r.lambda, r.seed, r.dir());
    }
    s
}

/// Reads a manifest, checking the header, that rows are numbered 0, 1, … in order,
/// and that each `dir` is the one its condition, λ and seed give.
pub fn read_manifest(path: &Path) -> Result<Vec<RunSpec>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let bad = |message: String| Error::BadTable { path: path.into(), table: "manifest", message };
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default();
    if header != MANIFEST_HEADER {
        return Err(bad(format!("line 1 is `{header}`, expected `{MANIFEST_HEADER}`")));
    }
    let mut runs = Vec::new();
    for (k, line) in lines.enumerate() {
        let at = k + 2;
        let column =
            |name: &str, value: &str, problem: &str| bad(format!("line {at}: column `{name}` = `{value}` {problem}"));
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != 5 {
            return Err(bad(format!("line {at}: {} fields, expected 5 ({MANIFEST_HEADER})", fields.len())));
        }
        let row: usize = fields[0].parse().map_err(|_| column("row", fields[0], "is not a row number"))?;
        if row != runs.len() {
            return Err(bad(format!(
                "line {at}: column `row` = {row}, expected {} (rows in order from 0)",
                runs.len()
            )));
        }
        let condition = Condition::from_name(fields[1]).ok_or_else(|| {
            let names: Vec<&str> = Condition::ALL.iter().map(|c| c.name()).collect();
            column("condition", fields[1], &format!("is not one of {names:?}"))
        })?;
        let lambda: f64 = fields[2].parse().map_err(|_| column("lambda", fields[2], "is not a number"))?;
        if !(lambda.is_finite() && lambda >= 0.0) {
            return Err(column("lambda", fields[2], "must be finite and >= 0"));
        }
        let seed: u64 = fields[3].parse().map_err(|_| column("seed", fields[3], "is not a seed (0 ..= 2^64 - 1)"))?;
        let run = RunSpec { row, condition, lambda, seed };
        if fields[4] != run.dir() {
            return Err(column("dir", fields[4], &format!("expected `{}`", run.dir())));
        }
        runs.push(run);
    }
    Ok(runs)
}
