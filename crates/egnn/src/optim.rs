//! Training utilities burn 0.22 lacks: global gradient-norm clipping and cosine annealing
//! with warm restarts (SGDR) that reports its restarts so the optimizer state can be reset.
//!
//! * [`clip_global_norm`]: g ← g · min(1, c / ‖g‖₂) with ‖g‖₂ over *all* parameters
//!   (PyTorch's `clip_grad_norm_`). burn's `GradientClipping::Norm` clips each parameter
//!   tensor separately, which changes the update direction.
//! * [`CosineWarmRestarts`]: Loshchilov and Hutter, "SGDR: Stochastic Gradient Descent with
//!   Warm Restarts", ICLR 2017: within cycle c of length T_c = T_0 · mult^c steps,
//!   η_t = η_min + ½(η_max − η_min)(1 + cos(π t / T_c)), t = 0..T_c − 1. Implements burn's
//!   [`LrScheduler`], so its state round-trips through `LrSchedulerRecord`.

use burn::lr_scheduler::{LrScheduler, LrSchedulerRecord};
use burn::module::{Module, ModuleVisitor, Param, ParamId};
use burn::optim::GradientsParams;
use burn::prelude::*;

use crate::error::Error;

struct SquaredNorm<'a> {
    grads: &'a GradientsParams,
    total: Option<Tensor<1>>,
}

impl ModuleVisitor for SquaredNorm<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.get::<D>(param.id) {
            let s = g.powi_scalar(2).sum();
            self.total = Some(match self.total.take() {
                Some(t) => t + s,
                None => s,
            });
        }
    }
}

struct Scale<'a> {
    grads: &'a mut GradientsParams,
    factor: f64,
    ids: Vec<ParamId>,
}

impl ModuleVisitor for Scale<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if self.ids.contains(&param.id) {
            return;
        }
        if let Some(g) = self.grads.remove::<D>(param.id) {
            self.grads.register::<D>(param.id, g.mul_scalar(self.factor));
            self.ids.push(param.id);
        }
    }
}

/// The global L2 norm of the gradients of `module`'s parameters.
pub fn global_grad_norm<M: Module>(module: &M, grads: &GradientsParams) -> f64 {
    let mut v = SquaredNorm { grads, total: None };
    module.visit(&mut v);
    v.total.map_or(0.0, |t| t.into_scalar::<f32>() as f64).sqrt()
}

/// Scales all gradients by min(1, `max_norm` / ‖g‖₂) (global norm, parameters visited in
/// module order; shared parameters scaled once). Returns the norm before clipping.
/// `max_norm` ≤ 0 disables clipping (the norm is still returned).
pub fn clip_global_norm<M: Module>(module: &M, grads: &mut GradientsParams, max_norm: f64) -> f64 {
    let norm = global_grad_norm(module, grads);
    if max_norm > 0.0 && norm > max_norm && norm.is_finite() {
        let mut v = Scale { grads, factor: max_norm / norm, ids: Vec::new() };
        module.visit(&mut v);
    }
    norm
}

/// Configuration of [`CosineWarmRestarts`].
#[derive(Config, Debug)]
pub struct CosineWarmRestartsConfig {
    /// Learning rate at the start of each cycle, η_max.
    pub max_lr: f64,
    /// Learning rate floor, η_min.
    #[config(default = 0.0)]
    pub min_lr: f64,
    /// First cycle length T_0 in scheduler steps.
    pub period: usize,
    /// Cycle length multiplier (1 = equal cycles, 2 = doubling).
    #[config(default = 2)]
    pub mult: usize,
}

impl CosineWarmRestartsConfig {
    /// Checks the values and builds the scheduler.
    pub fn init(&self) -> crate::Result<CosineWarmRestarts> {
        if !(self.max_lr.is_finite() && self.max_lr > 0.0) {
            return Err(Error::config("max_lr", self.max_lr, "must be finite and > 0"));
        }
        if !(self.min_lr >= 0.0 && self.min_lr <= self.max_lr) {
            return Err(Error::config("min_lr", self.min_lr, "must be in [0, max_lr]"));
        }
        if self.period == 0 {
            return Err(Error::config("period", self.period, "must be >= 1"));
        }
        if self.mult == 0 {
            return Err(Error::config("mult", self.mult, "must be >= 1"));
        }
        Ok(CosineWarmRestarts {
            max_lr: self.max_lr,
            min_lr: self.min_lr,
            period: self.period,
            mult: self.mult,
            state: SgdrState { cycle_start: 0, cycle_len: self.period, steps: 0, cycle: 0 },
            restarted: false,
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct SgdrState {
    /// Step index at which the current cycle began.
    cycle_start: usize,
    /// Length of the current cycle.
    cycle_len: usize,
    /// Steps taken so far.
    steps: usize,
    /// Current cycle number (0 = first).
    cycle: usize,
}

/// Cosine annealing with warm restarts (see the module docs).
#[derive(Debug, Clone)]
pub struct CosineWarmRestarts {
    max_lr: f64,
    min_lr: f64,
    period: usize,
    mult: usize,
    state: SgdrState,
    restarted: bool,
}

impl CosineWarmRestarts {
    /// True when the last [`LrScheduler::step`] began a new cycle (not the first one):
    /// the moment to reset the optimizer state if the schedule asks for it.
    pub fn restarted(&self) -> bool {
        self.restarted
    }

    /// The current cycle number (0-based) after the last step.
    pub fn cycle(&self) -> usize {
        self.state.cycle
    }

    /// Steps taken so far.
    pub fn steps(&self) -> usize {
        self.state.steps
    }

    /// The first cycle length T_0.
    pub fn period(&self) -> usize {
        self.period
    }
}

impl LrScheduler for CosineWarmRestarts {
    fn step(&mut self) -> f64 {
        let s = &mut self.state;
        let mut t = s.steps - s.cycle_start;
        self.restarted = false;
        if t >= s.cycle_len {
            s.cycle_start += s.cycle_len;
            s.cycle_len = s.cycle_len.saturating_mul(self.mult);
            s.cycle += 1;
            t = 0;
            self.restarted = true;
        }
        s.steps += 1;
        let x = std::f64::consts::PI * t as f64 / s.cycle_len as f64;
        self.min_lr + 0.5 * (self.max_lr - self.min_lr) * (1.0 + x.cos())
    }

    fn to_record(&self) -> LrSchedulerRecord {
        let s = &self.state;
        LrSchedulerRecord::new()
            .with_scalar("cycle_start", s.cycle_start)
            .with_scalar("cycle_len", s.cycle_len)
            .with_scalar("steps", s.steps)
            .with_scalar("cycle", s.cycle)
    }

    fn load_record(&mut self, record: LrSchedulerRecord) {
        let get = |k: &str| record.scalar::<usize>(k);
        if let (Some(cycle_start), Some(cycle_len), Some(steps), Some(cycle)) =
            (get("cycle_start"), get("cycle_len"), get("steps"), get("cycle"))
        {
            self.state = SgdrState { cycle_start, cycle_len, steps, cycle };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sgdr_cycles_double_and_restart() {
        let mut s = CosineWarmRestartsConfig::new(1.0, 2).with_min_lr(0.0).init().unwrap();
        let lrs: Vec<(f64, bool)> = (0..7).map(|_| (s.step(), s.restarted())).collect();
        // Cycle 0: 2 steps (1, 0.5); cycle 1: 4 steps (1, cos...); cycle 2 begins at step 6.
        assert_eq!(lrs[0], (1.0, false));
        assert!((lrs[1].0 - 0.5).abs() < 1e-12 && !lrs[1].1);
        assert_eq!(lrs[2], (1.0, true));
        assert!((lrs[3].0 - 0.5 * (1.0 + (std::f64::consts::PI / 4.0).cos())).abs() < 1e-12);
        assert!((lrs[4].0 - 0.5).abs() < 1e-12);
        assert!(!lrs[5].1);
        assert_eq!(lrs[6], (1.0, true));
        assert_eq!(s.cycle(), 2);
    }

    #[test]
    fn sgdr_record_round_trip_continues_the_schedule() {
        let config = CosineWarmRestartsConfig::new(0.1, 3).with_min_lr(0.01);
        let mut a = config.init().unwrap();
        for _ in 0..5 {
            a.step();
        }
        let mut b = config.init().unwrap();
        b.load_record(a.to_record());
        for _ in 0..10 {
            assert_eq!(a.step(), b.step());
            assert_eq!(a.restarted(), b.restarted());
        }
    }
}
