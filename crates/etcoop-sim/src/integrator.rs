//! The plant integrator: fixed-step classical Runge–Kutta (RK4, the default) or adaptive
//! Dormand–Prince 5(4) ([`Method::Dopri5`]), both landing exactly on event instants.
//!
//! **RK4** (the reference):
//! `integrate(t0, t1)` splits `[t0, t1]` into `n = ⌈(t1 − t0)/h⌉` equal sub-steps of size
//! `(t1 − t0)/n ≤ h`, so an interval that ends at a packet delivery or a sample instant is hit
//! exactly, and the step grid is a deterministic function of the event times. The applied torque
//! is constant over `[t0, t1]` (zero-order hold). After every sub-step the state is checked for
//! divergence. No allocation: the stage buffers are preallocated. Generic over [`OdePlant`]
//! (monomorphised: the planar plant's code path has no dispatch for other plants).
//!
//! **Dormand–Prince 5(4)** (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.5, Table 5.2): seven
//! stages, first same as last (six evaluations per accepted step), local extrapolation (the
//! 5th-order solution is kept), the embedded 4th-order solution as the error estimate. A step is
//! accepted when `max_i |err_i| / (tol (1 + max(|y_i|, |y_new,i|))) ≤ 1`; the next trial step is
//! `h · min(5, max(0.2, 0.9 err^(−1/5)))` (no growth right after a rejection), at most `h_max`
//! (`plant_step`). The torque is constant between event instants (zero-order hold), so the
//! right-hand side is smooth on every `[t0, t1]` and the step can grow up to `t1 − t0`: the
//! remaining span is split into `⌈(t1 − t)/h⌉` equal steps, so `t1` is hit exactly. The trial
//! step is carried across intervals; the grid is a deterministic function of the event times.
use crate::error::SimError;

/// How the plant is integrated between event instants.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Method {
    /// Classical RK4 with steps of at most `plant_step` (the reference; every built-in).
    #[default]
    Rk4,
    /// Adaptive Dormand–Prince 5(4) with mixed absolute/relative tolerance `tolerance` (per
    /// state component, `tol (1 + |y_i|)`) and steps of at most `plant_step`.
    Dopri5 {
        /// Error tolerance per step.
        tolerance: f64,
    },
}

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
    /// `ẏ` at an integrator stage: the same values as [`OdePlant::derivative`], but afterwards
    /// only [`OdePlant::constraint_residual`] need describe this state (the planar plant skips
    /// storing the scratch data nobody reads between stages). Default: `derivative`.
    #[inline]
    fn stage_derivative(
        &mut self,
        t: f64,
        y: &[f64],
        tau: &[f64],
        dy: &mut [f64],
    ) -> Result<(), SimError> {
        self.derivative(t, y, tau, dy)
    }
    /// Evaluate the plant at `(t, y, τ)` (its workspace then describes that state).
    fn evaluate(&mut self, t: f64, y: &[f64], tau: &[f64]) -> Result<(), SimError>;
    /// Largest grasp position error of the last evaluation, m.
    fn constraint_residual(&self) -> f64;
    /// Check the last evaluation against the divergence limits.
    fn check(&mut self, t: f64, y: &[f64]) -> Result<(), SimError>;
    /// Project `y` onto the state manifold after a step (default: nothing).
    #[inline]
    fn project(&self, _y: &mut [f64]) {}
    /// Whether [`OdePlant::project`] can change the state (then an evaluation at a projected
    /// state is never taken from a stage evaluated before the projection).
    const PROJECTS: bool = false;
}

/// Bitwise equality of two slices (NaN payloads and signed zeros told apart).
#[inline]
fn bits_eq(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Most RK4 sub-steps of one `integrate` call.
pub const MAX_SUBSTEPS: f64 = 1e9;

/// Dormand–Prince 5(4) coefficients (Hairer et al., Table 5.2).
mod dp {
    pub const C: [f64; 6] = [0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
    pub const A21: f64 = 0.2;
    pub const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
    pub const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
    pub const A5: [f64; 4] = [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
    ];
    pub const A6: [f64; 5] = [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
    ];
    /// 5th-order weights (= the seventh stage's row; b2 = 0).
    pub const B: [f64; 6] = [
        35.0 / 384.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
        0.0,
    ];
    /// `b − b̂` (5th minus embedded 4th order) for stages 1, 3, 4, 5, 6, 7.
    pub const E: [f64; 6] = [
        71.0 / 57600.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ];
}

/// Integrator stage buffers (the name is historical: it runs either [`Method`]).
#[derive(Clone, Debug)]
pub struct Rk4 {
    /// Maximum step, s.
    pub h: f64,
    /// The method.
    pub method: Method,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
    /// Dormand–Prince only: stages 5–7 and the candidate state.
    k5: Vec<f64>,
    k6: Vec<f64>,
    k7: Vec<f64>,
    ynew: Vec<f64>,
    /// Dormand–Prince: the next trial step, s.
    h_trial: f64,
    /// Dormand–Prince, first same as last across intervals: `k1` holds `f(fsal_t, ynew,
    /// fsal_tau)` (NaN: nothing held).
    fsal_t: f64,
    fsal_tau: Vec<f64>,
    /// RK4: `k1` holds `f(k1_t, k1_y, k1_tau)` from the final evaluation of the last interval
    /// (NaN: nothing held); the next step from that exact point reuses it.
    k1_t: f64,
    k1_y: Vec<f64>,
    k1_tau: Vec<f64>,
    /// Largest grasp position error seen at a stage-1 evaluation (m).
    pub max_residual: f64,
    /// Number of (accepted) steps taken.
    pub steps: u64,
    /// Dormand–Prince: rejected steps.
    pub rejected: u64,
}

impl Rk4 {
    /// RK4 buffers for a state of length `len`, maximum step `h`.
    pub fn new(len: usize, h: f64) -> Self {
        Self::with_method(len, h, Method::Rk4)
    }

    /// Buffers for `method`, state length `len`, maximum step `h`.
    pub fn with_method(len: usize, h: f64, method: Method) -> Self {
        let extra = if matches!(method, Method::Dopri5 { .. }) {
            len
        } else {
            0
        };
        Rk4 {
            h,
            method,
            k1: vec![0.0; len],
            k2: vec![0.0; len],
            k3: vec![0.0; len],
            k4: vec![0.0; len],
            tmp: vec![0.0; len],
            k5: vec![0.0; extra],
            k6: vec![0.0; extra],
            k7: vec![0.0; extra],
            ynew: vec![0.0; extra],
            h_trial: h,
            fsal_t: f64::NAN,
            fsal_tau: Vec::new(),
            k1_t: f64::NAN,
            k1_y: vec![0.0; len],
            k1_tau: Vec::new(),
            max_residual: 0.0,
            steps: 0,
            rejected: 0,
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
        // Stage evaluations: the workspace is only read for the residual here; `integrate`
        // ends with a full evaluation at t1. Stage 1 at the point of that evaluation (same t,
        // state and torque bits) is the derivative it already gave (and its residual is in
        // `max_residual`): the same numbers without a second evaluation.
        let held = !P::PROJECTS
            && self.k1_t.to_bits() == t.to_bits()
            && bits_eq(&self.k1_tau, tau)
            && bits_eq(&self.k1_y, y);
        self.k1_t = f64::NAN;
        if !held {
            plant.stage_derivative(t, y, tau, &mut self.k1)?;
            self.max_residual = self.max_residual.max(plant.constraint_residual());
        }
        // The stage updates element by element as `y[i] + 0.5 * dt * k[i]` etc. (the factors
        // `0.5 * dt` and `dt / 6.0` are evaluated first either way): zipped, without bounds checks.
        let (h2, h6) = (0.5 * dt, dt / 6.0);
        let stage = |tmp: &mut [f64], y: &[f64], h: f64, k: &[f64]| {
            for ((t, y), k) in tmp.iter_mut().zip(y).zip(k) {
                *t = y + h * k;
            }
        };
        stage(&mut self.tmp[..n], y, h2, &self.k1[..n]);
        plant.stage_derivative(t + 0.5 * dt, &self.tmp, tau, &mut self.k2)?;
        stage(&mut self.tmp[..n], y, h2, &self.k2[..n]);
        plant.stage_derivative(t + 0.5 * dt, &self.tmp, tau, &mut self.k3)?;
        stage(&mut self.tmp[..n], y, dt, &self.k3[..n]);
        plant.stage_derivative(t + dt, &self.tmp, tau, &mut self.k4)?;
        let ks = self.k1[..n]
            .iter()
            .zip(&self.k2[..n])
            .zip(&self.k3[..n])
            .zip(&self.k4[..n]);
        for (y, (((k1, k2), k3), k4)) in y.iter_mut().zip(ks) {
            *y += h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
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
        if let Method::Dopri5 { tolerance } = self.method {
            return self.integrate_dopri5(plant, t0, t1, y, tau, tolerance);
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
        // The full evaluation at t1, kept as the next interval's stage 1 (`step`).
        plant.derivative(t1, y, tau, &mut self.k1)?;
        self.max_residual = self.max_residual.max(plant.constraint_residual());
        self.k1_t = t1;
        self.k1_y.copy_from_slice(y);
        self.k1_tau.clear();
        self.k1_tau.extend_from_slice(tau);
        plant.check(t1, y)
    }

    /// Dormand–Prince 5(4) from `t0` to exactly `t1` (module docs).
    fn integrate_dopri5<P: OdePlant>(
        &mut self,
        plant: &mut P,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        tau: &[f64],
        tol: f64,
    ) -> Result<(), SimError> {
        let n = y.len();
        let mut t = t0;
        // k1 = f(t0, y0, τ): the last stage of the previous interval when it ended here with the
        // same torque and state (bitwise), else fresh (a new command was latched at t0).
        let reuse = !P::PROJECTS
            && self.fsal_t == t0
            && self.fsal_tau.as_slice() == tau
            && self.ynew.as_slice() == &*y;
        if !reuse {
            plant.derivative(t, y, tau, &mut self.k1)?;
            self.max_residual = self.max_residual.max(plant.constraint_residual());
        }
        self.fsal_t = f64::NAN;
        let mut after_reject = false;
        // `k7` holds the evaluation at the current (t, y) and the plant's workspace too.
        let mut ws_current = true;
        let mut iterations = 0u64;
        while t < t1 {
            iterations += 1;
            if iterations as f64 > MAX_SUBSTEPS {
                return Err(SimError::Config(format!(
                    "adaptive plant step: more than {MAX_SUBSTEPS:e} steps in [{t0}, {t1}]"
                )));
            }
            let rem = t1 - t;
            let trial = self.h_trial.min(self.h);
            let nf = ((rem / trial) - 1e-9).ceil().max(1.0);
            let h = if nf <= 1.0 { rem } else { rem / nf };
            let (k1, k2, k3, k4, k5, k6, k7, tmp) = (
                &self.k1,
                &mut self.k2,
                &mut self.k3,
                &mut self.k4,
                &mut self.k5,
                &mut self.k6,
                &mut self.k7,
                &mut self.tmp,
            );
            for i in 0..n {
                tmp[i] = y[i] + h * dp::A21 * k1[i];
            }
            plant.stage_derivative(t + dp::C[0] * h, tmp, tau, k2)?;
            for i in 0..n {
                tmp[i] = y[i] + h * (dp::A3[0] * k1[i] + dp::A3[1] * k2[i]);
            }
            plant.stage_derivative(t + dp::C[1] * h, tmp, tau, k3)?;
            for i in 0..n {
                tmp[i] = y[i] + h * (dp::A4[0] * k1[i] + dp::A4[1] * k2[i] + dp::A4[2] * k3[i]);
            }
            plant.stage_derivative(t + dp::C[2] * h, tmp, tau, k4)?;
            for i in 0..n {
                tmp[i] = y[i]
                    + h * (dp::A5[0] * k1[i]
                        + dp::A5[1] * k2[i]
                        + dp::A5[2] * k3[i]
                        + dp::A5[3] * k4[i]);
            }
            plant.stage_derivative(t + dp::C[3] * h, tmp, tau, k5)?;
            for i in 0..n {
                tmp[i] = y[i]
                    + h * (dp::A6[0] * k1[i]
                        + dp::A6[1] * k2[i]
                        + dp::A6[2] * k3[i]
                        + dp::A6[3] * k4[i]
                        + dp::A6[4] * k5[i]);
            }
            plant.stage_derivative(t + h, tmp, tau, k6)?;
            // Stages 2–6 only feed the next stages; stage 7 (at the candidate state) is the full
            // evaluation the workspace keeps when the step is accepted.
            let ynew = &mut self.ynew;
            for i in 0..n {
                ynew[i] = y[i]
                    + h * (dp::B[0] * k1[i]
                        + dp::B[1] * k3[i]
                        + dp::B[2] * k4[i]
                        + dp::B[3] * k5[i]
                        + dp::B[4] * k6[i]);
            }
            if ynew.iter().any(|v| !v.is_finite()) {
                return Err(SimError::Diverged {
                    t: t + h,
                    reason: "state is not finite".into(),
                });
            }
            plant.derivative(t + h, ynew, tau, k7)?;
            let mut err = 0.0f64;
            for i in 0..n {
                let e = h
                    * (dp::E[0] * k1[i]
                        + dp::E[1] * k3[i]
                        + dp::E[2] * k4[i]
                        + dp::E[3] * k5[i]
                        + dp::E[4] * k6[i]
                        + dp::E[5] * k7[i]);
                let sc = tol * (1.0 + y[i].abs().max(ynew[i].abs()));
                err = err.max(e.abs() / sc);
            }
            if err.is_nan() {
                return Err(SimError::Diverged {
                    t: t + h,
                    reason: "integration error estimate is not finite".into(),
                });
            }
            let factor = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            if err <= 1.0 {
                t = if h == rem { t1 } else { t + h };
                y.copy_from_slice(&self.ynew);
                plant.project(y);
                std::mem::swap(&mut self.k1, &mut self.k7);
                self.max_residual = self.max_residual.max(plant.constraint_residual());
                self.steps += 1;
                self.h_trial = (h * if after_reject {
                    factor.min(1.0)
                } else {
                    factor
                })
                .min(self.h);
                after_reject = false;
                ws_current = !P::PROJECTS;
                if P::PROJECTS && t < t1 {
                    // The stage at the projected state.
                    plant.derivative(t, y, tau, &mut self.k1)?;
                }
            } else {
                self.rejected += 1;
                self.h_trial = h * factor;
                after_reject = true;
                if self.h_trial < 1e-12 * (t1 - t0).max(1e-9) {
                    return Err(SimError::Diverged {
                        t,
                        reason: format!(
                            "adaptive plant step fell to {:e} s (error {err:e} at tolerance {tol:e})",
                            self.h_trial
                        ),
                    });
                }
                // The plant's workspace now describes the rejected stage 7.
                ws_current = false;
            }
        }
        if !ws_current {
            plant.evaluate(t1, y, tau)?;
            self.max_residual = self.max_residual.max(plant.constraint_residual());
        } else {
            // `k1` is f(t1, y1, τ) (swapped in from the accepted step's k7).
            self.fsal_t = t1;
            self.fsal_tau.clear();
            self.fsal_tau.extend_from_slice(tau);
        }
        plant.check(t1, y)
    }
}
