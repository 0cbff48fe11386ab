//! `[fluid]`: the lattice-Boltzmann solvent. A scene without this table runs no fluid
//! solver at all: u = σ = ω = 0 at every particle.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Collision operator of the D2Q9 solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Collision {
    /// Single relaxation time (Bhatnagar–Gross–Krook).
    Bgk,
    /// Two relaxation times with a magic parameter.
    Trt,
    /// Multiple relaxation times with the non-shear rates at 1; the most stable near τ = ½.
    Mrt,
}

/// Floating-point precision of the lattice populations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// 32-bit floats with shifted storage f − w_i.
    F32,
    /// 64-bit floats.
    F64,
}

/// The flow a fluid-only run starts from (the `lbm` CLI and the stability sweep); the
/// coupled `simulate` stage starts the fluid at rest whatever this says.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
#[value(rename_all = "snake_case")]
pub enum Flow {
    /// ρ = ρ0, u = 0.
    Rest,
    /// Decaying Taylor–Green vortex u = U(−cos kx sin ky, sin kx cos ky), k = 2π m / L,
    /// started at the analytic pressure; decays as exp(−2νk²t).
    TaylorGreen,
    /// Decaying shear wave u_x = U sin(ky); decays as exp(−νk²t).
    ShearWave,
    /// Kolmogorov flow: body force f_x = ρ0 ν k² U sin(ky) driving the steady profile
    /// u_x = U sin(ky), started at rest.
    Kolmogorov,
}

/// The fluid and its coupling to the swimmers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FluidConfig {
    /// Lattice nodes per box side; dx = box.side / nodes. Default 40 (dx = 0.25 = a/2
    /// for the default diameter, so a swimmer's dipole spans a few nodes).
    pub nodes: usize,
    /// Kinematic viscosity ν (length² / time). Default 1.
    pub viscosity: f64,
    /// Mass density ρ0 of the fluid at rest (mass / length²). Default 1.
    pub density: f64,
    /// Particle steps per lattice step; the lattice time step is `substeps · time.dt`.
    /// Default 1.
    pub substeps: usize,
    /// Collision operator. Default `bgk`.
    pub collision: Collision,
    /// TRT magic parameter Λ. Default 3/16 (exact wall location for bounce-back, and
    /// the usual choice for stability).
    pub magic: f64,
    /// Precision of the populations. Default `f64`.
    pub precision: Precision,
    /// Dipole strength p (force); pusher for p > 0. Default 0.5.
    pub dipole_strength: f64,
    /// Dipole half-length ℓ (length): forces at r_i ± ℓ e_i. Default 0.25 (one node).
    pub dipole_length: f64,
    /// Traction coupling κ (length): the force κ σ(r_i)·e_i on each particle. Default 0.5.
    pub traction: f64,
    /// Rotate particles by half the local vorticity. Default true.
    pub vorticity_rotation: bool,
    /// Largest lattice Mach number |u_lb|·√3 before the run stops as diverging.
    /// Default 0.3 (a warning is printed above 0.1).
    pub max_mach: f64,
    /// Initial flow of fluid-only runs (`lbm` CLI). Default `rest`.
    pub flow: Flow,
    /// Velocity amplitude U of `flow` (length / time). Default 1 (for the paper scene,
    /// u_lb = U·dt/dx = 0.004, lattice Mach 0.007).
    pub flow_velocity: f64,
    /// Wavenumber of `flow` in periods per box side, m ≥ 1 (k = 2π m / L). Default 1.
    pub flow_modes: usize,
    /// If set, the simulation uses the coarsest of `nodes`, `nodes`/2, `nodes`/4, … (at
    /// least 8 per side) whose Taylor–Green velocity error (relative L2, a vortex of
    /// `flow_velocity` and `flow_modes` at this viscosity and time step, after one viscous
    /// decay time) is at most this value (`lbm::resolution`). Default: none (use `nodes`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_error: Option<f64>,
}

impl Default for FluidConfig {
    fn default() -> Self {
        Self {
            nodes: 40,
            viscosity: 1.0,
            density: 1.0,
            substeps: 1,
            collision: Collision::Bgk,
            magic: 3.0 / 16.0,
            precision: Precision::F64,
            dipole_strength: 0.5,
            dipole_length: 0.25,
            traction: 0.5,
            vorticity_rotation: true,
            max_mach: 0.3,
            flow: Flow::Rest,
            flow_velocity: 1.0,
            flow_modes: 1,
            target_error: None,
        }
    }
}

/// Lattice units derived from a fluid config and the particle time step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeUnits {
    /// Node spacing dx (length).
    pub dx: f64,
    /// Lattice time step (time).
    pub dt: f64,
    /// Kinematic viscosity in lattice units, ν·dt/dx².
    pub nu_lb: f64,
    /// Relaxation time τ = 3 ν_lb + ½.
    pub tau: f64,
    /// Rest density ρ0 (mass / length²), which is 1 in lattice units.
    pub rho0: f64,
}

impl LatticeUnits {
    /// Velocity in lattice units, u·dt/dx.
    pub fn velocity_to_lattice(&self, u: f64) -> f64 {
        u * self.dt / self.dx
    }
    /// Velocity from lattice units, u_lb·dx/dt.
    pub fn velocity_from_lattice(&self, u_lb: f64) -> f64 {
        u_lb * self.dx / self.dt
    }
    /// Position (length) to lattice coordinates, x/dx (node ix sits at x = ix·dx).
    pub fn position_to_lattice(&self, x: f64) -> f64 {
        x / self.dx
    }
    /// A point force F (force = mass·length/time²) applied at one node, spread over its
    /// cell dx², to lattice force density: F·dt²/(ρ0·dx³). Lattice momentum Σρu then
    /// grows by this per lattice step, i.e. scene momentum by F·dt.
    pub fn point_force_to_lattice(&self, f: f64) -> f64 {
        f * self.dt * self.dt / (self.rho0 * self.dx * self.dx * self.dx)
    }
    /// A body force density (force / length²) to lattice units: f·dt²/(ρ0·dx).
    pub fn force_density_to_lattice(&self, f: f64) -> f64 {
        f * self.dt * self.dt / (self.rho0 * self.dx)
    }
    /// Density from lattice units, ρ_lb·ρ0.
    pub fn density_from_lattice(&self, rho_lb: f64) -> f64 {
        rho_lb * self.rho0
    }
    /// Stress (force / length in 2D) from lattice units, σ_lb·ρ0·dx²/dt².
    pub fn stress_from_lattice(&self, s_lb: f64) -> f64 {
        s_lb * self.rho0 * self.dx * self.dx / (self.dt * self.dt)
    }
    /// Vorticity or velocity gradient (1 / time) from lattice units, ω_lb/dt.
    pub fn rate_from_lattice(&self, w_lb: f64) -> f64 {
        w_lb / self.dt
    }
    /// Total momentum Σ_nodes ρ_lb u_lb to scene units (mass·length/time): ·ρ0·dx³/dt.
    pub fn momentum_from_lattice(&self, p_lb: f64) -> f64 {
        p_lb * self.rho0 * self.dx * self.dx * self.dx / self.dt
    }
    /// Total mass Σ_nodes ρ_lb to scene units: ·ρ0·dx².
    pub fn mass_from_lattice(&self, m_lb: f64) -> f64 {
        m_lb * self.rho0 * self.dx * self.dx
    }
}

impl FluidConfig {
    /// Lattice units for a particle time step `dt` and a box of side `side`.
    pub fn units(&self, side: f64, dt: f64) -> LatticeUnits {
        let dx = side / self.nodes as f64;
        let dt_lb = dt * self.substeps as f64;
        let nu_lb = self.viscosity * dt_lb / (dx * dx);
        LatticeUnits { dx, dt: dt_lb, nu_lb, tau: 3.0 * nu_lb + 0.5, rho0: self.density }
    }

    /// Checks ranges; τ > ½ is checked by [`crate::Scene::validate`], which knows dt.
    pub fn validate(&self) -> Result<()> {
        if self.nodes < 4 || self.nodes > 1 << 16 {
            return Err(Error::invalid("fluid.nodes", self.nodes, "must be in 4..=65536"));
        }
        if self.substeps == 0 {
            return Err(Error::invalid("fluid.substeps", self.substeps, "must be >= 1"));
        }
        if let Some(t) = self.target_error
            && !(t.is_finite() && t > 0.0)
        {
            return Err(Error::invalid("fluid.target_error", t, "must be finite and > 0"));
        }
        for (key, v) in [("fluid.viscosity", self.viscosity), ("fluid.density", self.density)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(key, v, "must be finite and > 0"));
            }
        }
        if !(self.magic.is_finite() && self.magic > 0.0) {
            return Err(Error::invalid("fluid.magic", self.magic, "must be finite and > 0"));
        }
        for (key, v) in [("fluid.dipole_strength", self.dipole_strength), ("fluid.traction", self.traction)] {
            if !v.is_finite() {
                return Err(Error::invalid(key, v, "must be finite"));
            }
        }
        if !(self.dipole_length.is_finite() && self.dipole_length >= 0.0) {
            return Err(Error::invalid("fluid.dipole_length", self.dipole_length, "must be >= 0"));
        }
        if !(self.max_mach.is_finite() && self.max_mach > 0.0 && self.max_mach < 1.0) {
            return Err(Error::invalid("fluid.max_mach", self.max_mach, "must be in (0, 1)"));
        }
        if !(self.flow_velocity.is_finite() && self.flow_velocity >= 0.0) {
            return Err(Error::invalid("fluid.flow_velocity", self.flow_velocity, "must be finite and >= 0"));
        }
        if self.flow_modes == 0 || self.flow_modes > self.nodes / 2 {
            return Err(Error::invalid(
                "fluid.flow_modes",
                self.flow_modes,
                format!("must be in 1..=nodes/2 = {} (resolvable on the lattice)", self.nodes / 2),
            ));
        }
        Ok(())
    }
}
