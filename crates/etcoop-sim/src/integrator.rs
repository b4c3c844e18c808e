//! Fixed-step classical Runge–Kutta (RK4) that lands exactly on event instants.
//!
//! `integrate(t0, t1)` splits `[t0, t1]` into `n = ⌈(t1 − t0)/h⌉` equal sub-steps of size
//! `(t1 − t0)/n ≤ h`, so an interval that ends at a packet delivery or a sample instant is hit
//! exactly, and the step grid is a deterministic function of the event times. The applied torque
//! is constant over `[t0, t1]` (zero-order hold). After every sub-step the state is checked for
//! divergence. No allocation: the stage buffers are preallocated. Generic over [`OdePlant`]
//! (monomorphised: the planar plant's code path is the same as before the spatial plant existed).
use crate::error::SimError;

/// What the integrator needs of a plant whose motion is an ODE `ẏ = f(t, y, τ)`: the derivative,
/// a final evaluation at the end of an interval, the grasp residual of the last evaluation, the
/// divergence check, and an optional projection of the state back onto its manifold after each
/// step (the spatial plant renormalises its quaternion; the planar plant has nothing to do).
pub trait OdePlant {
    /// `ẏ = f(t, y, τ)` into `dy`.
    fn derivative(
        &mut self,
        t: f64,
        y: &[f64],
        tau: &[f64],
        dy: &mut [f64],
    ) -> Result<(), SimError>;
    /// Evaluate the plant at `(t, y, τ)` (its workspace then describes that state).
    fn evaluate(&mut self, t: f64, y: &[f64], tau: &[f64]) -> Result<(), SimError>;
    /// Largest grasp position error of the last evaluation, m.
    fn constraint_residual(&self) -> f64;
    /// Check the last evaluation against the divergence limits.
    fn check(&mut self, t: f64, y: &[f64]) -> Result<(), SimError>;
    /// Project `y` onto the state manifold after a step (default: nothing).
    #[inline]
    fn project(&self, _y: &mut [f64]) {}
}

/// Most RK4 sub-steps of one `integrate` call.
pub const MAX_SUBSTEPS: f64 = 1e9;

/// RK4 stage buffers.
#[derive(Clone, Debug)]
pub struct Rk4 {
    /// Maximum step, s.
    pub h: f64,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
    /// Largest grasp position error seen at a stage-1 evaluation (m).
    pub max_residual: f64,
    /// Number of RK4 steps taken.
    pub steps: u64,
}

impl Rk4 {
    /// Buffers for a state of length `len`, maximum step `h`.
    pub fn new(len: usize, h: f64) -> Self {
        Rk4 {
            h,
            k1: vec![0.0; len],
            k2: vec![0.0; len],
            k3: vec![0.0; len],
            k4: vec![0.0; len],
            tmp: vec![0.0; len],
            max_residual: 0.0,
            steps: 0,
        }
    }

    /// One RK4 step of size `dt` from `(t, y)` in place.
    pub fn step<P: OdePlant>(
        &mut self,
        plant: &mut P,
        t: f64,
        y: &mut [f64],
        dt: f64,
        tau: &[f64],
    ) -> Result<(), SimError> {
        let n = y.len();
        plant.derivative(t, y, tau, &mut self.k1)?;
        self.max_residual = self.max_residual.max(plant.constraint_residual());
        for i in 0..n {
            self.tmp[i] = y[i] + 0.5 * dt * self.k1[i];
        }
        plant.derivative(t + 0.5 * dt, &self.tmp, tau, &mut self.k2)?;
        for i in 0..n {
            self.tmp[i] = y[i] + 0.5 * dt * self.k2[i];
        }
        plant.derivative(t + 0.5 * dt, &self.tmp, tau, &mut self.k3)?;
        for i in 0..n {
            self.tmp[i] = y[i] + dt * self.k3[i];
        }
        plant.derivative(t + dt, &self.tmp, tau, &mut self.k4)?;
        for i in 0..n {
            y[i] += dt / 6.0 * (self.k1[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
        }
        plant.project(y);
        self.steps += 1;
        Ok(())
    }

    /// Integrate from `t0` to exactly `t1` with constant `tau`, checking divergence after each step
    /// (the check uses the stage-1 evaluation of the next step, or a final evaluation at `t1`).
    pub fn integrate<P: OdePlant>(
        &mut self,
        plant: &mut P,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        tau: &[f64],
    ) -> Result<(), SimError> {
        let span = t1 - t0;
        if span <= 0.0 {
            return Ok(());
        }
        let nf = ((span / self.h) - 1e-9).ceil().max(1.0);
        // A step count that does not fit (h subnormal, span huge) is a configuration error;
        // compile bounds duration / plant_step far below this.
        if nf.is_nan() || nf > MAX_SUBSTEPS {
            return Err(SimError::Config(format!(
                "plant step {} s splits [{t0}, {t1}] into {nf:e} steps (limit {MAX_SUBSTEPS:e})",
                self.h
            )));
        }
        let n = nf as usize;
        let dt = span / n as f64;
        for s in 0..n {
            let t = t0 + s as f64 * dt;
            self.step(plant, t, y, dt, tau)?;
            if y.iter().any(|v| !v.is_finite()) {
                return Err(SimError::Diverged {
                    t: t + dt,
                    reason: "state is not finite".into(),
                });
            }
        }
        plant.evaluate(t1, y, tau)?;
        self.max_residual = self.max_residual.max(plant.constraint_residual());
        plant.check(t1, y)
    }
}
