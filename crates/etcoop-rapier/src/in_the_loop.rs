//! The spatial system on the rapier3d engine (docs/theory.md §12) behind the simulator's engine
//! interface ([`SpatialEngine`]): `plant.engine = "rapier"`. A [`RapierSpatialPlant`] becomes the
//! loop's plant with `PlantKind::from(plant)`.
//!
//! The engine steps its own world; this wrapper mirrors its state into the flat spatial state
//! `y = [q, q̇, p_o, quat_o, ν_o]` after every integration, so sensors, trace rows and
//! divergence checks read the same layout as with the exact plant. The exact plant
//! ([`SpatialPlant`]) is kept as a *shadow* evaluated at the engine's state: it gives the initial
//! state (inverse kinematics and an admissible start twist), the model's kinematics for the
//! grasp residual (the tools' poses from the model's forward kinematics at rapier's joint angles
//! against rapier's object pose: an independent measure of rapier's weld error), σ_min and the
//! divergence limits. Its closed-chain solve does not move anything. The wrenches in the trace
//! and the sensor samples are rapier's (the impulse welds' constraint forces of the last step,
//! arm 1's derived from the object's Newton–Euler equation with the default multibody weld);
//! before the first step, the exact plant's at the start state.
//!
//! Time: an integration `[t0, t1]` is split into `⌈(t1 − t0)/dt⌉` equal rapier steps of at most
//! `dt`, so it lands exactly on event instants; the disturbance is evaluated at the start of each
//! step (the exact plant evaluates it at every RK4 stage). Joint friction is the model's (the
//! same `SpatialBody` parameters the exact plant reads): viscous `b` as rapier's joint damping,
//! Coulomb `f_c` as its dry joint friction ([`crate::engine`]).
use crate::engine::RapierOptions;
use crate::error::RapierError;
use crate::RapierPlant;
use etcoop_model::spatial::se3::{rotation_to_quat, Pose};
use etcoop_sim::engine::SpatialEngine;
use etcoop_sim::error::SimError;
use etcoop_sim::integrator::Rk4;
use etcoop_sim::plant_kind::PlantKind;
use etcoop_sim::spatial_plant::SpatialPlant;

/// The rapier engine with its exact-plant shadow.
pub struct RapierSpatialPlant {
    /// The exact plant, evaluated at the engine's state (see the module doc).
    pub exact: SpatialPlant,
    /// Engine options.
    pub options: RapierOptions,
    engine: Option<RapierPlant>,
    stepped: bool,
    /// Held command plus the local servos' torques (scratch, Σn).
    tau_servo: Vec<f64>,
}

impl Clone for RapierSpatialPlant {
    /// A clone before the run starts (the engine is built by `initial_state`). A running rapier
    /// world is not cloned: the clone starts over from the initial state.
    fn clone(&self) -> Self {
        RapierSpatialPlant {
            exact: self.exact.clone(),
            options: self.options.clone(),
            engine: None,
            stepped: false,
            tau_servo: self.tau_servo.clone(),
        }
    }
}

impl std::fmt::Debug for RapierSpatialPlant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RapierSpatialPlant")
            .field("options", &self.options)
            .field("engine", &self.engine)
            .finish_non_exhaustive()
    }
}

fn sim_error(e: RapierError) -> SimError {
    match e {
        RapierError::Diverged { t, reason } => SimError::Diverged {
            t,
            reason: format!("rapier: {reason}"),
        },
        other => SimError::Config(other.to_string()),
    }
}

impl RapierSpatialPlant {
    /// The engine for `exact`'s system, start and limits; `options` must be validated.
    pub fn new(exact: SpatialPlant, options: RapierOptions) -> Self {
        let nj = exact.nj();
        RapierSpatialPlant {
            exact,
            options,
            engine: None,
            stepped: false,
            tau_servo: vec![0.0; nj],
        }
    }

    /// The rapier engine (after [`initial_state`](Self::initial_state)).
    pub fn engine(&self) -> Option<&RapierPlant> {
        self.engine.as_ref()
    }
}

impl From<RapierSpatialPlant> for PlantKind {
    fn from(p: RapierSpatialPlant) -> Self {
        PlantKind::from_engine(p)
    }
}

impl SpatialEngine for RapierSpatialPlant {
    fn name(&self) -> &'static str {
        "rapier"
    }

    fn exact(&self) -> &SpatialPlant {
        &self.exact
    }

    fn restart(&self) -> Box<dyn SpatialEngine> {
        Box::new(self.clone())
    }

    /// The exact plant's initial state (inverse kinematics, admissible twist), and the rapier
    /// world built at it.
    fn initial_state(&mut self) -> Result<Vec<f64>, SimError> {
        let y = self.exact.initial_state()?;
        let nj = self.exact.nj();
        let twist: [f64; 6] = std::array::from_fn(|c| y[2 * nj + 7 + c]);
        let engine = RapierPlant::with_velocity(
            &self.exact.model,
            &y[..nj],
            &y[nj..2 * nj],
            &twist,
            &self.options,
        )
        .map_err(sim_error)?;
        self.engine = Some(engine);
        self.stepped = false;
        Ok(y)
    }

    /// Evaluate the shadow at `(t, y, τ)` and put rapier's wrenches in its workspace (once the
    /// engine has stepped).
    fn evaluate(&mut self, t: f64, y: &[f64], tau: &[f64]) -> Result<(), SimError> {
        self.exact.evaluate(t, y, tau)?;
        if let (true, Some(e)) = (self.stepped, &self.engine) {
            self.exact
                .ws
                .wrench
                .copy_from_slice(e.interaction_wrenches());
        }
        Ok(())
    }

    /// The exact plant's divergence checks on the mirrored state (σ_min included).
    fn check(&mut self, t: f64, y: &[f64]) -> Result<(), SimError> {
        self.exact.check(t, y)?;
        self.exact.check_sigma(t)
    }

    /// Step the engine from `t0` to exactly `t1` under `tau`, mirror its state into `y`, and end
    /// with the evaluation at `t1` and its check. Counts the rapier steps in `rk.steps` and the
    /// grasp residual in `rk.max_residual`.
    fn integrate(
        &mut self,
        rk: &mut Rk4,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        tau: &[f64],
    ) -> Result<(), SimError> {
        let Some(engine) = self.engine.as_mut() else {
            return Err(SimError::Config(
                "rapier engine used before its initial state".into(),
            ));
        };
        debug_assert!((engine.time() - t0).abs() < 1e-9);
        let before = engine.steps();
        let exact = &self.exact;
        let dofs = exact.dofs();
        if exact.servos().iter().any(Option::is_some) {
            // Local servos act on the engine's state at every rapier step (the exact plant
            // applies them in every RK4 stage): the same steps as `advance_to`, one at a time.
            let span = t1 - t0;
            let n = ((span / self.options.dt) - 1e-9).ceil().max(1.0) as usize;
            let h = span / n as f64;
            for k in 0..n {
                exact.servo_torques(engine.q(), engine.qd(), &mut self.tau_servo);
                for (s, t) in self.tau_servo.iter_mut().zip(tau) {
                    *s += t;
                }
                let tk = if k + 1 == n {
                    t1
                } else {
                    t0 + (k + 1) as f64 * h
                };
                engine
                    .advance_to(tk, &self.tau_servo, |t, out| {
                        exact.disturbance.eval(t, dofs, out)
                    })
                    .map_err(sim_error)?;
            }
        } else {
            engine
                .advance_to(t1, tau, |t, out| exact.disturbance.eval(t, dofs, out))
                .map_err(sim_error)?;
        }
        rk.steps += engine.steps() - before;
        self.stepped = true;
        mirror(engine, y);
        self.evaluate(t1, y, tau)?;
        rk.max_residual = rk.max_residual.max(self.exact.constraint_residual());
        self.check(t1, y)
    }
}

/// Write the engine's state into the flat spatial state, keeping the quaternion's sign
/// continuous with the previous one.
fn mirror(e: &RapierPlant, y: &mut [f64]) {
    let nj = e.q().len();
    y[..nj].copy_from_slice(e.q());
    y[nj..2 * nj].copy_from_slice(e.qd());
    let x: Pose = e.object_pose();
    let p = x.translation;
    y[2 * nj..2 * nj + 3].copy_from_slice(&[p.x, p.y, p.z]);
    let mut quat = rotation_to_quat(&x.rotation);
    let prev = &y[2 * nj + 3..2 * nj + 7];
    if quat.iter().zip(prev).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
        quat.iter_mut().for_each(|v| *v = -*v);
    }
    y[2 * nj + 3..2 * nj + 7].copy_from_slice(&quat);
    y[2 * nj + 7..2 * nj + 13].copy_from_slice(&e.object_twist());
}
