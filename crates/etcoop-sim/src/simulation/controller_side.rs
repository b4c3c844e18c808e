//! The controller side of the loop: controller, trigger rule and their state. Given a
//! measurement it produces a decision: transmit this torque frame, or hold.
//!
//! [`ControllerPort`] is what the loop needs from a controller side; [`ControllerSide`] is the
//! in-process implementation. Another implementation can put the controller elsewhere (a
//! controller process reached over a real network answers the same two questions: the decision
//! and the frame).
use crate::config::TriggerReference;
use crate::controllers::{Controller, Measurement, Reference, StatePart};
use crate::error::SimError;
use crate::triggers::{TriggerContext, TriggerRule};

/// The outcome of one controller evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Decision {
    /// Transmit the frame [`ControllerPort::command`] returns.
    Send,
    /// Transmit nothing: the actuator keeps its command.
    Hold,
}

/// The inputs of one controller evaluation.
#[derive(Clone, Copy, Debug)]
pub struct ControllerInput<'a> {
    /// Evaluation time, s.
    pub t: f64,
    /// Control period (the controller state advances by it), s.
    pub dt: f64,
    /// What the controller sees.
    pub measurement: Measurement<'a>,
    /// Desired object motion at `t`, if the scenario has a reference.
    pub reference: Option<&'a Reference>,
    /// The torque the actuator holds, as reported with the sensor data (Σn).
    pub applied: &'a [f64],
}

/// Counters of the controller side.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControllerCounters {
    /// Controller evaluations.
    pub evaluations: u64,
    /// Frames the trigger sent.
    pub transmissions: u64,
    /// Smallest time between two transmissions, s (`+inf` with fewer than two): a whole
    /// number of control periods times the period when the evaluations sit on the grid
    /// `t = k·dt` (they do in the loop), else the difference of the times.
    pub min_inter_event: f64,
}

/// What the loop needs from a controller side.
pub trait ControllerPort: Send {
    /// Evaluate the controller and the trigger on `input`. An error stops the run (divergence).
    fn evaluate(&mut self, input: &ControllerInput) -> Result<Decision, SimError>;
    /// The frame of the last [`Decision::Send`]: sequence number (1, 2, …) and torque (Σn).
    fn command(&self) -> (u64, &[f64]);
    /// The controller's `(V, D)` for the trace, if it exposes them (same answer for the whole run).
    fn signals(&self) -> Option<(f64, f64)>;
    /// Controller name (summary).
    fn name(&self) -> String;
    /// Trigger rule name (summary).
    fn trigger_name(&self) -> String;
    /// Counters so far.
    fn counters(&self) -> ControllerCounters;
    /// The parameter estimates Λ̂ the controller holds now (`None`: a law that does not adapt,
    /// or a port that cannot see them).
    fn estimates(&self) -> Option<&[f64]> {
        None
    }
    /// Names of the estimates ([`Controller::estimate_names`]; empty without [`Self::estimates`]).
    fn estimate_names(&self) -> Vec<String> {
        Vec::new()
    }
    /// Their true values on `plant` ([`Controller::estimate_truth`]).
    fn estimate_truth(&self, _plant: &crate::plant_kind::PlantKind) -> Option<Vec<f64>> {
        None
    }
}

/// Controller, trigger and their state, in process.
pub struct ControllerSide {
    controller: Box<dyn Controller>,
    trigger: Box<dyn TriggerRule>,
    trigger_reference: TriggerReference,
    xc: Vec<f64>,
    xt: Vec<f64>,
    parts: Vec<StatePart>,
    /// Where Λ̂ is in `xc`, when the controller names its estimates.
    estimates: Option<std::ops::Range<usize>>,
    tau_cmd: Vec<f64>,
    tau_sent: Vec<f64>,
    seq: u64,
    /// Time of the last transmission and its index on the evaluation grid (`None` off it).
    last_tx: Option<(f64, Option<u64>)>,
    counters: ControllerCounters,
}

impl ControllerSide {
    /// Wire `controller` and `trigger` for `nj` joints; the controller state starts at
    /// `Controller::init_state`, the trigger state at zero.
    pub fn new(
        mut controller: Box<dyn Controller>,
        trigger: Box<dyn TriggerRule>,
        trigger_reference: TriggerReference,
        nj: usize,
    ) -> Self {
        let mut xc = vec![0.0; controller.state_len()];
        controller.init_state(&mut xc);
        let xt = vec![0.0; trigger.state_len()];
        let parts = controller.state_parts();
        let names = controller.estimate_names().len();
        let estimates = parts
            .iter()
            .find(|p| p.name == "lambda_hat")
            .map(|p| p.range.clone())
            .filter(|r| names > 0 && r.len() == names && r.end <= xc.len());
        ControllerSide {
            controller,
            trigger,
            trigger_reference,
            xc,
            xt,
            parts,
            estimates,
            tau_cmd: vec![0.0; nj],
            tau_sent: vec![0.0; nj],
            seq: 0,
            last_tx: None,
            counters: ControllerCounters {
                min_inter_event: f64::INFINITY,
                ..Default::default()
            },
        }
    }

    /// The controller state vector.
    pub fn controller_state(&self) -> &[f64] {
        &self.xc
    }

    /// The named parts of the controller state (e.g. `lambda_hat`, the parameter estimates).
    pub fn state_parts(&self) -> &[StatePart] {
        &self.parts
    }

    /// One named part of the controller state, e.g. `state_part("lambda_hat")` = Λ̂.
    pub fn state_part(&self, name: &str) -> Option<&[f64]> {
        self.parts
            .iter()
            .find(|p| p.name == name)
            .map(|p| &self.xc[p.range.clone()])
    }

    /// The trigger rule's state vector (e.g. ν of the dynamic rule).
    pub fn trigger_state(&self) -> &[f64] {
        &self.xt
    }

    /// The last computed command τ_cmd (Σn), sent or not.
    pub fn commanded(&self) -> &[f64] {
        &self.tau_cmd
    }

    /// The last transmitted command τ̄ (Σn).
    pub fn last_sent(&self) -> &[f64] {
        &self.tau_sent
    }

    /// The controller.
    pub fn controller(&self) -> &dyn Controller {
        self.controller.as_ref()
    }

    /// The trigger rule.
    pub fn trigger(&self) -> &dyn TriggerRule {
        self.trigger.as_ref()
    }
}

/// `k` with `t = k·dt` (to 1e-9 of a period), or `None` off the grid: the loop evaluates at
/// `t_k = k·dt`, so inter-event times are whole numbers of periods, free of the float noise of
/// `t_b − t_a`.
fn grid_index(t: f64, dt: f64) -> Option<u64> {
    let x = t / dt;
    let k = x.round();
    (dt > 0.0 && k >= 0.0 && (x - k).abs() <= 1e-9).then_some(k as u64)
}

impl ControllerPort for ControllerSide {
    fn evaluate(&mut self, input: &ControllerInput) -> Result<Decision, SimError> {
        let t = input.t;
        self.controller.update(
            &input.measurement,
            input.reference,
            &mut self.xc,
            input.dt,
            &mut self.tau_cmd,
        )?;
        self.counters.evaluations += 1;
        if let Some(i) = self.tau_cmd.iter().position(|v| !v.is_finite()) {
            return Err(SimError::Diverged {
                t,
                reason: format!("controller output tau[{i}] is not finite"),
            });
        }
        let reference_tau = match self.trigger_reference {
            TriggerReference::Applied => input.applied,
            TriggerReference::Sent => &self.tau_sent,
        };
        let ctx = TriggerContext {
            t,
            dt: input.dt,
            tau: &self.tau_cmd,
            tau_sent: reference_tau,
            signals: self.controller.signals(),
            first: self.seq == 0,
        };
        if !self.trigger.decide(&ctx, &mut self.xt)? {
            return Ok(Decision::Hold);
        }
        self.trigger.on_sent(&ctx, &mut self.xt);
        self.seq += 1;
        self.tau_sent.copy_from_slice(&self.tau_cmd);
        self.counters.transmissions += 1;
        let k = grid_index(t, input.dt);
        if let Some((tl, kl)) = self.last_tx {
            let gap = match (kl, k) {
                (Some(a), Some(b)) => b.saturating_sub(a) as f64 * input.dt,
                _ => t - tl,
            };
            self.counters.min_inter_event = self.counters.min_inter_event.min(gap);
        }
        self.last_tx = Some((t, k));
        Ok(Decision::Send)
    }

    fn command(&self) -> (u64, &[f64]) {
        (self.seq, &self.tau_sent)
    }

    fn signals(&self) -> Option<(f64, f64)> {
        self.controller
            .signals()
            .map(|s| (s.lyapunov, s.dissipation))
    }

    fn name(&self) -> String {
        self.controller.name()
    }

    fn trigger_name(&self) -> String {
        self.trigger.name()
    }

    fn counters(&self) -> ControllerCounters {
        self.counters
    }

    fn estimates(&self) -> Option<&[f64]> {
        self.estimates.clone().map(|r| &self.xc[r])
    }

    fn estimate_names(&self) -> Vec<String> {
        if self.estimates.is_some() {
            self.controller.estimate_names()
        } else {
            Vec::new()
        }
    }

    fn estimate_truth(&self, plant: &crate::plant_kind::PlantKind) -> Option<Vec<f64>> {
        let n = self.estimates.as_ref()?.len();
        self.controller
            .estimate_truth(plant)
            .filter(|t| t.len() == n)
    }
}
