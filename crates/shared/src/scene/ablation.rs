//! `[ablation]`: the conditions × seeds × strengths study of DESIGN §8.
//!
//! `cargo xtask ablation` expands these keys into one training run per (condition,
//! strength, seed): the full model at every `lambdas` value, the EGNN alone, the EGNN
//! with the refinement network and no structural term, and the refinement with each
//! alternative structural penalty at every strength of its list, all with the same
//! seeds `seed`, `seed + 1`, …, `seed + seeds − 1`. With the defaults that is
//! 5 × 5 + 5 + 5 + 3 × 2 × 5 = 65 runs.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Seeds and sweeps of the ablation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AblationConfig {
    /// Number of training seeds per condition. Default 5.
    pub seeds: usize,
    /// λ_topo values swept for the full model. Must contain `learning.lambda_topo`
    /// (the full model there is the reference of the paired tests). Default
    /// [0, 0.01, 0.05, 0.1, 0.5].
    pub lambdas: Vec<f64>,
    /// Training epochs per ablation run (a smaller budget than `learning.epochs`).
    /// Default 60.
    pub epochs: usize,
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
            epochs: 60,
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
        if self.epochs == 0 {
            return Err(Error::invalid("ablation.epochs", self.epochs, "must be >= 1"));
        }
        check_list("lambdas", &self.lambdas, true)?;
        // A zero-strength penalty is condition (ii) again.
        check_list("l1_strengths", &self.l1_strengths, false)?;
        check_list("l0_strengths", &self.l0_strengths, false)?;
        check_list("modularity_strengths", &self.modularity_strengths, false)?;
        Ok(())
    }
}

/// One ablation condition of DESIGN §8.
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
}

impl Condition {
    /// Every condition, in manifest and report order.
    pub const ALL: [Condition; 6] =
        [Condition::Full, Condition::Egnn, Condition::Refine, Condition::L1, Condition::L0, Condition::Modularity];

    /// The name used in manifests, directories and the `metrics` table.
    pub fn name(self) -> &'static str {
        match self {
            Condition::Full => "full",
            Condition::Egnn => "egnn",
            Condition::Refine => "refine",
            Condition::L1 => "l1",
            Condition::L0 => "l0",
            Condition::Modularity => "modularity",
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
    /// λ_topo for [`Condition::Full`], the penalty strength for L1, L0 and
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
    /// The strengths swept for `condition` (`[0]` for the two without a term).
    pub fn strengths(&self, condition: Condition) -> Vec<f64> {
        match condition {
            Condition::Full => self.lambdas.clone(),
            Condition::Egnn | Condition::Refine => vec![0.0],
            Condition::L1 => self.l1_strengths.clone(),
            Condition::L0 => self.l0_strengths.clone(),
            Condition::Modularity => self.modularity_strengths.clone(),
        }
    }

    /// Every run: each condition over its strengths, each with the seeds
    /// `base_seed + k` for `k < seeds` (the same seeds for every condition), in the
    /// order condition, strength, seed. `seeds` overrides `self.seeds` (the command's
    /// `--seeds`); it must be ≥ 1 and the seeds must fit in u64.
    pub fn runs(&self, base_seed: u64, seeds: usize) -> Result<Vec<RunSpec>> {
        if seeds == 0 {
            return Err(Error::invalid("ablation.seeds", seeds, "must be >= 1"));
        }
        if base_seed.checked_add(seeds as u64 - 1).is_none() {
            return Err(Error::invalid("seed", base_seed, format!("+ {} seeds overflows u64", seeds)));
        }
        let mut runs = Vec::new();
        for condition in Condition::ALL {
            for lambda in self.strengths(condition) {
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
    fn default_expansion_has_65_runs() {
        let runs = AblationConfig::default().runs(20261212, 5).unwrap();
        assert_eq!(runs.len(), 5 * 5 + 5 + 5 + 3 * 2 * 5);
        assert!(runs.iter().enumerate().all(|(k, r)| r.row == k));
        assert_eq!(runs[0].dir(), "condition=full/lambda=0/seed=20261212");
        assert_eq!(runs[24].dir(), "condition=full/lambda=0.5/seed=20261216");
        assert_eq!(runs[64].dir(), "condition=modularity/lambda=0.1/seed=20261216");
        for c in Condition::ALL {
            assert_eq!(Condition::from_name(c.name()), Some(c));
        }
        assert_eq!(Condition::from_name("L1"), None);
        let e = AblationConfig::default().runs(u64::MAX - 2, 5).unwrap_err().to_string();
        assert!(e.contains("overflows"), "{e}");
        assert!(AblationConfig::default().runs(1, 0).is_err());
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
