//! The scene: the single source of truth for a run (model.md §2).
//!
//! A scene is a TOML file with one table per section. Every key has a documented
//! default, so an empty file is a valid scene (the study's scale). Unknown keys, wrong
//! types and out-of-range values are errors that name the key:
//!
//! ```
//! let err = shared::Scene::from_toml_str("[fluid]\ntua = 0.8\n", "scene.toml").unwrap_err();
//! assert!(err.to_string().contains("tua"));
//! ```
//!
//! A scene without a `[fluid]` table models no fluid: no lattice is built and the
//! stress and flow seen by the particles are zero.

mod ablation;
mod domain;
mod fluid;
mod force;
mod graph;
mod learning;
mod noise;
mod particles;
mod record;
mod time;
mod topology;

pub use ablation::{AblationConfig, Condition, MANIFEST_HEADER, RunSpec, manifest_csv, read_manifest};
pub use domain::BoxConfig;
pub use fluid::{Collision, Flow, FluidConfig, LatticeUnits, Precision};
pub use force::ForceConfig;
pub use graph::{GraphConfig, NeighbourMethod};
pub use learning::{LambdaTopo, LearningConfig, RefineInputs, SplitBy};
pub use noise::NoiseConfig;
pub use particles::ParticlesConfig;
pub use record::RecordConfig;
pub use time::TimeConfig;
pub use topology::{LossForm, TopologyConfig};

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The paper-scale scene shipped as `data/scenes/paper.toml`, embedded so that the
/// pipeline runs with no file at all.
pub const DEFAULT_SCENE_TOML: &str = include_str!("../../../../data/scenes/paper.toml");

/// A whole scene. See each section's type for its keys, units and defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scene {
    /// Human-readable name, used in reports. Default `"scene"`.
    pub name: String,
    /// Master seed of the run; every random stream is derived from it. Default 1.
    pub seed: u64,
    /// `[box]`: the periodic box.
    #[serde(rename = "box")]
    pub domain: BoxConfig,
    /// `[particles]`.
    pub particles: ParticlesConfig,
    /// `[force]`: the pair-force law.
    pub force: ForceConfig,
    /// `[fluid]`: absent means no fluid solver runs.
    pub fluid: Option<FluidConfig>,
    /// `[noise]`.
    pub noise: NoiseConfig,
    /// `[time]`.
    pub time: TimeConfig,
    /// `[record]`.
    pub record: RecordConfig,
    /// `[graph]`.
    pub graph: GraphConfig,
    /// `[learning]`.
    pub learning: LearningConfig,
    /// `[topology]`.
    pub topology: TopologyConfig,
    /// `[ablation]`.
    pub ablation: AblationConfig,
}

impl Default for Scene {
    fn default() -> Self {
        Self {
            name: "scene".into(),
            seed: 1,
            domain: BoxConfig::default(),
            particles: ParticlesConfig::default(),
            force: ForceConfig::default(),
            fluid: None,
            noise: NoiseConfig::default(),
            time: TimeConfig::default(),
            record: RecordConfig::default(),
            graph: GraphConfig::default(),
            learning: LearningConfig::default(),
            topology: TopologyConfig::default(),
            ablation: AblationConfig::default(),
        }
    }
}

impl Scene {
    /// Parses and validates a scene from TOML text; `origin` names the file in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self> {
        let scene: Scene = toml::from_str(text).map_err(|e| syntax_error(text, origin, &e))?;
        scene.validate()?;
        Ok(scene)
    }

    /// Reads, parses and validates a scene file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The scene at `path`, or the embedded default scene when there is none: what every
    /// binary's `--scene` means.
    pub fn load_or_default(path: Option<&Path>) -> Result<Self> {
        match path {
            Some(path) => Self::load(path),
            None => Ok(Self::embedded_default()),
        }
    }

    /// The embedded default scene (`data/scenes/paper.toml`).
    pub fn embedded_default() -> Self {
        Self::from_toml_str(DEFAULT_SCENE_TOML, "<embedded paper.toml>")
            .expect("the embedded default scene is validated by a test")
    }

    /// Checks every section and the constraints between sections.
    pub fn validate(&self) -> Result<()> {
        self.domain.validate()?;
        self.particles.validate()?;
        self.force.validate()?;
        self.noise.validate()?;
        self.time.validate()?;
        self.record.validate()?;
        self.graph.validate()?;
        self.learning.validate()?;
        self.topology.validate()?;
        self.ablation.validate()?;
        let half = self.domain.side / 2.0;
        if self.force.cutoff >= half {
            return Err(Error::invalid(
                "force.cutoff",
                self.force.cutoff,
                format!("must be < box.side / 2 = {half} (the minimum image is ambiguous beyond it)"),
            ));
        }
        if self.record.start > self.time.steps {
            return Err(Error::invalid(
                "record.start",
                self.record.start,
                format!("must be <= time.steps = {} (nothing would be recorded)", self.time.steps),
            ));
        }
        if let Some(fluid) = &self.fluid {
            fluid.validate()?;
            let units = fluid.units(self.domain.side, self.time.dt);
            if units.tau <= 0.5 {
                return Err(Error::invalid(
                    "fluid.viscosity",
                    fluid.viscosity,
                    format!("gives lattice relaxation time tau = {:.6}, which must be > 1/2", units.tau),
                ));
            }
        }
        Ok(())
    }

    /// Lattice units of the fluid, if the scene has one.
    pub fn lattice_units(&self) -> Option<LatticeUnits> {
        self.fluid.as_ref().map(|f| f.units(self.domain.side, self.time.dt))
    }

    /// The scene as canonical TOML (every key, defaults filled in).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scene always serialises")
    }

    /// Hash of the whole scene (hex BLAKE3 of its canonical JSON form).
    pub fn hash(&self) -> String {
        crate::provenance::hash_json(self)
    }
}

/// Turns a TOML deserialisation error into a one-line message with line, column and
/// the key at fault.
fn syntax_error(text: &str, origin: &str, err: &toml::de::Error) -> Error {
    let (line, column) = match err.span() {
        Some(span) => line_column(text, span.start),
        None => (1, 1),
    };
    let mut message = err.message().replace('\n', " ").trim().to_string();
    // Name the key on the offending line when the parser's message does not.
    if let Some(src) = text.lines().nth(line.saturating_sub(1))
        && let Some((key, _)) = src.split_once('=')
    {
        let key = key.trim();
        if !key.is_empty() && !message.contains(key) {
            message = format!("key `{key}`: {message}");
        }
    }
    Error::SceneSyntax { path: origin.to_string(), line, column, message }
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}
