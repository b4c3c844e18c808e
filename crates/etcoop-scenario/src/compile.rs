//! Spec → runnable scenario. All validation happens here, once (style.md §2).
use crate::check::{above_minus_one, at_most, in_range, whole_multiple};
pub use crate::check::{finite, gains, non_negative, positive, unit_open};
pub use crate::compiled::Compiled;
use crate::error::ScenarioError;
use crate::sections::{
    check_belief, check_disturbance, check_interference, check_noise, check_reference,
    check_trigger, check_trigger_signals, depends_on, plant_limits, scale_link, scale_object,
};
use crate::spec::BeliefSpec;
use crate::spec::{ControllerSpec, Evaluation, ScenarioSpec, TriggerSpec};
pub use crate::validate::field;
use crate::validate::{MAX_ARMS, MAX_PLANT_STEPS, MAX_SAMPLES};
use etcoop_model::{ArmModel, Grasp, Link, ModelError, ObjectModel, SystemModel};
use etcoop_sim::controllers::adaptation::AdaptationParams;
use etcoop_sim::controllers::adaptive_backstepping::{
    Backstepping, BacksteppingParams, InitialEstimate, Variant,
};
use etcoop_sim::controllers::gravity_compensation::GravityCompensation;
use etcoop_sim::controllers::passive::Passive;
use etcoop_sim::controllers::regressor::{RegressorKind, RegressorTerms};
use etcoop_sim::controllers::Controller;
use etcoop_sim::plant::{DivergenceLimits, Plant};
use etcoop_sim::reference::Trajectory;
use etcoop_sim::triggers::{
    dynamic::Dynamic, fixed::Fixed, lyapunov::Lyapunov, relative::Relative,
    state_error::StateError, switching::Switching, time_triggered::TimeTriggered, TriggerRule,
};
use etcoop_sim::RunConfig;

fn model_error(e: ModelError) -> ScenarioError {
    match e {
        ModelError::InvalidParameter {
            field: f,
            reason,
            value,
        } => field(f, format!("{reason}, got {value}")),
        ModelError::Unreachable { arm, .. } | ModelError::Singular { arm, .. } => field(
            format!("object.initial_pose (arm {})", arm + 1),
            format!("{e}; {}", depends_on(arm)),
        ),
        other => field("(model)", other.to_string()),
    }
}

/// Duration, sample time and plant step: whole samples, bounded work (limits table).
fn check_timing(spec: &ScenarioSpec) -> Result<(), ScenarioError> {
    at_most(
        "sample_time",
        spec.sample_time,
        "duration",
        spec.duration,
        " s",
    )?;
    at_most(
        "plant_step",
        spec.plant_step(),
        "sample_time",
        spec.sample_time,
        "",
    )?;
    let samples = spec.duration / spec.sample_time;
    if samples > MAX_SAMPLES {
        return Err(field(
            "duration",
            format!(
                "{samples:.3e} samples (duration / sample_time) exceed the limit of {MAX_SAMPLES:e}: shorten the run or increase sample_time"
            ),
        ));
    }
    whole_multiple("duration", spec.duration, spec.sample_time, "sample_time")?;
    in_range(
        "plant.tolerance",
        spec.plant.tolerance,
        1e-14,
        1e-2,
        "the dopri5 error tolerance per step",
    )?;
    let steps = spec.duration / spec.plant_step();
    if steps > MAX_PLANT_STEPS {
        return Err(field(
            "plant_step",
            format!(
                "{steps:.3e} plant steps (duration / plant_step) exceed the limit of {MAX_PLANT_STEPS:e}"
            ),
        ));
    }
    Ok(())
}

/// Validate and compile a spec.
pub fn compile(spec: ScenarioSpec) -> Result<Compiled, ScenarioError> {
    crate::check::name("name", &spec.name)?;
    positive("duration", spec.duration)?;
    positive("sample_time", spec.sample_time)?;
    if let Some(h) = spec.plant_step {
        positive("plant_step", h)?;
    }
    check_timing(&spec)?;
    if crate::spatial::is_spatial(&spec) {
        return crate::spatial::compile_spatial(spec);
    }
    crate::spatial::require_planar(&spec)?;
    if spec.plant.engine != crate::spec::Engine::Exact {
        return Err(field(
            "plant.engine",
            "the rapier engine needs spatial arms (preset or urdf); planar scenarios run on `exact`",
        ));
    }
    crate::spatial::rapier_options(&spec.plant)?;
    let x0 = spec.object.initial_pose.expect("checked by require_planar");
    finite("object.initial_pose", &x0)?;
    finite("object.initial_velocity", &spec.object.initial_velocity)?;
    if spec.arms.is_empty() {
        return Err(field("arms", "at least one arm is needed"));
    }
    if spec.arms.len() > MAX_ARMS {
        return Err(field(
            "arms",
            format!("{} arms exceed the limit of {MAX_ARMS}", spec.arms.len()),
        ));
    }
    for (i, a) in spec.arms.iter().enumerate() {
        if !a.name.is_empty() {
            crate::check::name(&format!("arms[{i}].name"), &a.name)?;
        }
        for (j, l) in a.links.iter().enumerate() {
            // A real link has extent: its inertia about the centre of mass is positive (with 0
            // and the centre of mass on the joint axis the joint would have no inertia at all).
            if let Some(v) = l.inertia {
                positive(format!("arms[{i}].links[{j}].inertia"), v)?;
            }
        }
    }
    let arms: Vec<ArmModel> = spec
        .arms
        .iter()
        .enumerate()
        .map(|(i, a)| ArmModel {
            name: if a.name.is_empty() {
                format!("arm{}", i + 1)
            } else {
                a.name.clone()
            },
            base: a.base.expect("checked by require_planar"),
            base_angle: a.base_angle,
            links: a
                .links
                .iter()
                .map(|l| Link {
                    length: l.length,
                    offset: l.offset,
                    mass: l.mass,
                    com: l.com.unwrap_or([l.length / 2.0, 0.0]),
                    inertia: l.inertia.unwrap_or(l.mass * l.length * l.length / 12.0),
                    gear_ratio: l.gear_ratio,
                    rotor_inertia: l.rotor_inertia,
                    friction: l.friction,
                    coulomb: l.coulomb,
                    coulomb_velocity: l.coulomb_velocity,
                })
                .collect(),
            tool_offset: a
                .tool_offset
                .unwrap_or([a.links.last().map(|l| l.length).unwrap_or(0.0), 0.0]),
            tool_angle: a.tool_angle,
            elbow: a.elbow.expect("checked by require_planar"),
        })
        .collect();
    let grasps = spec
        .arms
        .iter()
        .map(|a| Grasp {
            point: a.grasp.point.expect("checked by require_planar"),
            angle: a.grasp.angle,
        })
        .collect();
    let model = SystemModel {
        arms,
        object: ObjectModel {
            mass: spec.object.mass,
            inertia: spec.object.inertia.expect("checked by require_planar"),
            length: spec.object.length,
            height: spec.object.height,
        },
        grasps,
        gravity: spec.gravity,
        baumgarte_kp: spec.plant.baumgarte_kp,
        baumgarte_kd: spec.plant.baumgarte_kd,
    };
    model.validate().map_err(model_error)?;
    for (i, a) in model.arms.iter().enumerate() {
        if a.dof() != 3 {
            return Err(field(
                format!("arms[{i}].links"),
                format!(
                    "planar arms need 3 links for closed-form IK, got {}",
                    a.dof()
                ),
            ));
        }
    }
    let dofs: Vec<usize> = model.arms.iter().map(|a| a.dof()).collect();
    check_disturbance(&spec.disturbance, &dofs)?;
    // Start configuration: reachable and non-singular.
    model.grasp_configuration(x0).map_err(model_error)?;
    let limits = plant_limits(&spec.plant)?;
    check_initial_speed(&model, &spec, &limits)?;
    check_controller(&spec.controller)?;
    check_belief(&spec.belief)?;
    check_harmonics(&spec)?;
    let force = match &spec.controller {
        ControllerSpec::Ab(p) | ControllerSpec::Auab(p) | ControllerSpec::Proposed(p) => {
            Some(&p.force)
        }
        ControllerSpec::EtSmc(p) => Some(&p.force),
        ControllerSpec::EtAc(p) => Some(&p.force),
        _ => None,
    };
    if let Some(f) = force {
        let k3 = 3 * model.n_arms();
        if !f.desired.is_empty() && f.desired.len() != k3 {
            return Err(field(
                "controller.force.desired",
                format!(
                    "needs {k3} values (3 per arm) or none, got {}",
                    f.desired.len()
                ),
            ));
        }
    }
    check_trigger(&spec.trigger)?;
    check_noise(&spec.sensors.noise)?;
    spec.network.validate().map_err(|(f, m)| field(f, m))?;
    check_interference(&spec)?;
    let kernels = crate::sections::kernel_config(&spec)?;
    let run = RunConfig {
        scenario: spec.name.clone(),
        duration: spec.duration,
        sample_time: spec.sample_time,
        plant_step: spec.plant_step(),
        integrator: spec.plant.method(),
        x0,
        v0: spec.object.initial_velocity,
        reference: spec.reference.clone(),
        continuous: spec.trigger_evaluation == Evaluation::Continuous,
        trigger_reference: spec.trigger_reference,
        sensors: spec.sensors,
        seed: spec.seed,
        kernels,
    };
    let c = Compiled {
        spec,
        model,
        spatial: None,
        run,
        limits,
        notes: Vec::new(),
    };
    check_reference(&c)?;
    check_trigger_signals(&c)?;
    Ok(c)
}

/// The start must not already exceed the joint-speed limit.
fn check_initial_speed(
    model: &SystemModel,
    spec: &ScenarioSpec,
    limits: &DivergenceLimits,
) -> Result<(), ScenarioError> {
    let x0 = spec.object.initial_pose.expect("checked by require_planar");
    let q = model.grasp_configuration(x0).map_err(model_error)?;
    let qd = model.grasp_velocity(&q, x0, spec.object.initial_velocity);
    if let Some(v) = qd
        .iter()
        .map(|v| v.abs())
        .find(|v| v.is_nan() || *v > limits.max_joint_speed)
    {
        return Err(field(
            "object.initial_velocity",
            format!(
                "needs a joint speed of {v:.3e} rad/s at the start, above plant.max_joint_speed = {}",
                limits.max_joint_speed
            ),
        ));
    }
    Ok(())
}

fn check_model_error(v: f64) -> Result<(), ScenarioError> {
    Ok(above_minus_one("controller.model_error", v)?)
}

fn check_force(
    f: &etcoop_sim::controllers::object_space::ForceLoopParams,
) -> Result<(), ScenarioError> {
    gains("force.kfp", &[f.kfp], false)?;
    gains("force.kfi", &[f.kfi], false)?;
    Ok(finite("controller.force.desired", &f.desired)?)
}

/// Largest number of harmonics of the disturbance regressor.
pub const MAX_HARMONICS: usize = 16;

fn check_adaptation(a: &AdaptationParams) -> Result<(), ScenarioError> {
    for (n, v) in [
        ("adaptation.gain", a.gain),
        ("adaptation.physical", a.physical),
        ("adaptation.friction", a.friction),
        ("adaptation.disturbance", a.disturbance),
        ("adaptation.bound", a.bound),
        ("adaptation.disturbance_max", a.disturbance_max),
        ("adaptation.prediction", a.prediction),
    ] {
        gains(n, &[v], false)?;
    }
    // λ_m > 0: the excitation memory forgets at rate λ_m, so it stays bounded
    // (‖Q‖ ≤ sup‖φ‖²/λ_m); `prediction = 0` is how the prediction term is switched off.
    gains("adaptation.memory", &[a.memory], true)?;
    gains("adaptation.payload_max", &a.payload_max, false)?;
    Ok(gains("adaptation.friction_max", &a.friction_max, false)?)
}

fn check_terms(t: &RegressorTerms) -> Result<(), ScenarioError> {
    if t.harmonics > MAX_HARMONICS {
        return Err(field(
            "controller.regressor_terms.harmonics",
            format!("at most {MAX_HARMONICS}, got {}", t.harmonics),
        ));
    }
    if let Some(f) = t.frequency {
        positive("controller.regressor_terms.frequency", f)?;
    }
    Ok(())
}

/// Harmonics need a fundamental frequency: the controller's own or a periodic reference's.
fn check_harmonics(spec: &ScenarioSpec) -> Result<(), ScenarioError> {
    let terms = match &spec.controller {
        ControllerSpec::Ab(p) | ControllerSpec::Auab(p) | ControllerSpec::Proposed(p)
            if p.regressor == RegressorKind::Cooperative =>
        {
            &p.regressor_terms
        }
        ControllerSpec::EtAc(p) => &p.regressor_terms,
        _ => return Ok(()),
    };
    if terms.harmonics > 0 && terms.frequency.is_none() && reference_frequency(spec).is_none() {
        if let Some(Trajectory::Lemniscate { rate, .. }) = &spec.reference {
            return Err(field(
                "reference.rate",
                format!(
                    "must be non-zero here: the {} harmonics of controller.regressor_terms take their fundamental frequency from the lemniscate's rate (or set controller.regressor_terms.frequency), got {rate}",
                    terms.harmonics
                ),
            ));
        }
        return Err(field(
            "controller.regressor_terms.harmonics",
            format!(
                "{} harmonics need controller.regressor_terms.frequency or a periodic reference (lemniscate)",
                terms.harmonics
            ),
        ));
    }
    Ok(())
}

/// The fundamental frequency of the scenario's reference, rad/s (`None`: not periodic).
fn reference_frequency(spec: &ScenarioSpec) -> Option<f64> {
    match &spec.reference {
        Some(Trajectory::Lemniscate { rate, .. }) if *rate != 0.0 => Some(rate.abs()),
        _ => None,
    }
}

fn check_backstepping(p: &BacksteppingParams) -> Result<(), ScenarioError> {
    gains("c1", &p.c1, false)?;
    gains("c2", &p.c2, true)?;
    for (n, v) in [
        ("c3", p.c3),
        ("kappa", p.kappa),
        ("damping_max", p.damping_max),
        ("phi_norm_scale", p.phi_norm_scale),
    ] {
        gains(n, &[v], false)?;
    }
    check_adaptation(&p.adaptation)?;
    check_terms(&p.regressor_terms)?;
    gains("delta", &[p.delta], true)?;
    check_force(&p.force)?;
    if let Some(sr) = &p.sr_inverse {
        crate::check::sr_inverse("controller.sr_inverse", sr)?;
    }
    if p.regressor == RegressorKind::Cooperative
        && p.initial_estimate == InitialEstimate::Zero
        && p.adaptation.bound < 1.0
    {
        return Err(field(
            "controller.adaptation.bound",
            format!(
                "must be >= 1 with initial_estimate = \"zero\" (the projection band [(1 - b), (1 + b)] x belief must contain 0), got {}",
                p.adaptation.bound
            ),
        ));
    }
    check_model_error(p.model_error)
}

fn check_smc(p: &etcoop_sim::controllers::et_smc::EtSmcParams) -> Result<(), ScenarioError> {
    gains("c", &p.c, false)?;
    gains("k", &p.k, false)?;
    gains("beta", &[p.beta], false)?;
    check_force(&p.force)?;
    check_model_error(p.model_error)
}

fn check_ac(p: &etcoop_sim::controllers::et_ac::EtAcParams) -> Result<(), ScenarioError> {
    gains("lambda", &p.lambda, false)?;
    gains("k", &p.k, true)?;
    check_adaptation(&p.adaptation)?;
    check_terms(&p.regressor_terms)?;
    check_force(&p.force)?;
    if let Some(sr) = &p.sr_inverse {
        crate::check::sr_inverse("controller.sr_inverse", sr)?;
    }
    check_model_error(p.model_error)
}

fn check_controller(c: &ControllerSpec) -> Result<(), ScenarioError> {
    match c {
        ControllerSpec::None => Ok(()),
        ControllerSpec::Ab(p) | ControllerSpec::Auab(p) | ControllerSpec::Proposed(p) => {
            check_backstepping(p)
        }
        ControllerSpec::EtSmc(p) => check_smc(p),
        ControllerSpec::EtAc(p) => check_ac(p),
        ControllerSpec::Spatial(_) => Err(field(
            "controller.kind",
            "holds spatial parameters; a planar scenario reads its law with the planar ones (load it from a scenario file)",
        )),
        ControllerSpec::GravityCompensation { model_error } => check_model_error(*model_error),
    }
}

/// The controller's belief of the system: the plant's masses, inertias and friction scaled by
/// the `[belief]` factors and then by `1 + model_error` (masses and inertias; the controller's
/// own extra error); geometry and the friction's regularisation exact.
pub fn belief(model: &SystemModel, b: &BeliefSpec, model_error: f64) -> SystemModel {
    let s = 1.0 + model_error;
    let mut m = model.clone();
    for a in &mut m.arms {
        for l in &mut a.links {
            let fr = (&mut l.friction, &mut l.coulomb);
            scale_link(b, s, &mut l.mass, &mut l.inertia, &mut l.rotor_inertia, fr);
        }
    }
    scale_object(b, s, &mut m.object.mass, &mut m.object.inertia);
    m
}

impl Compiled {
    /// A fresh plant of this scenario's kind (planar, spatial, or spatial on rapier).
    pub fn plant_kind(&self) -> etcoop_sim::plant_kind::PlantKind {
        match &self.spatial {
            Some(s) => {
                let exact = etcoop_sim::spatial_plant::SpatialPlant::new(
                    s.model.clone(),
                    self.spec.disturbance.clone(),
                    self.limits.clone(),
                    s.start.clone(),
                )
                .with_servos(crate::spatial::servos(&self.spec.controller, &s.model));
                match &s.rapier {
                    #[cfg(feature = "rapier")]
                    Some(o) => etcoop_rapier::RapierSpatialPlant::new(exact, o.clone()).into(),
                    #[cfg(not(feature = "rapier"))]
                    Some(o) => match *o {},
                    None => exact.into(),
                }
            }
            None => self.plant().into(),
        }
    }

    /// A fresh planar plant for this scenario (a spatial scenario's is
    /// [`Compiled::plant_kind`]).
    pub fn plant(&self) -> Plant {
        Plant::new(
            self.model.clone(),
            self.spec.disturbance.clone(),
            self.limits.clone(),
        )
    }

    /// A fresh controller for this scenario.
    pub fn controller(&self) -> Box<dyn Controller> {
        if let Some(s) = &self.spatial {
            return crate::spatial::controller_3d(
                &self.spec.controller,
                &s.model,
                &self.spec.belief,
            );
        }
        match &self.spec.controller {
            ControllerSpec::None => Box::new(Passive),
            ControllerSpec::GravityCompensation { model_error } => Box::new(
                GravityCompensation::new(belief(&self.model, &self.spec.belief, *model_error)),
            ),
            ControllerSpec::Ab(p) => self.backstepping(Variant::Ab, p),
            ControllerSpec::Auab(p) => self.backstepping(Variant::Auab, p),
            ControllerSpec::Proposed(p) => self.backstepping(Variant::Proposed, p),
            ControllerSpec::EtSmc(p) => Box::new(etcoop_sim::controllers::et_smc::EtSmc::new(
                p.clone(),
                belief(&self.model, &self.spec.belief, p.model_error),
            )),
            ControllerSpec::EtAc(p) => {
                let mut p = p.clone();
                p.regressor_terms = self.terms(&p.regressor_terms);
                let b = belief(&self.model, &self.spec.belief, p.model_error);
                Box::new(etcoop_sim::controllers::et_ac::EtAc::new(p, b))
            }
            // check_controller rejects the spatial laws in planar scenarios.
            ControllerSpec::Spatial(_) => Box::new(Passive),
        }
    }

    /// The regressor terms with the harmonics' frequency filled in from the reference.
    pub fn terms(&self, t: &RegressorTerms) -> RegressorTerms {
        let mut t = t.clone();
        if t.frequency.is_none() {
            t.frequency = reference_frequency(&self.spec);
        }
        if t.frequency.is_none() {
            t.harmonics = 0;
        }
        t
    }

    fn backstepping(&self, v: Variant, p: &BacksteppingParams) -> Box<dyn Controller> {
        let mut p = p.clone();
        p.regressor_terms = self.terms(&p.regressor_terms);
        let b = belief(&self.model, &self.spec.belief, p.model_error);
        Box::new(Backstepping::new(v, p, b))
    }

    /// The controller's belief model (after `[belief]` and the controller's `model_error`).
    pub fn belief_model(&self) -> SystemModel {
        let me = match &self.spec.controller {
            ControllerSpec::Ab(p) | ControllerSpec::Auab(p) | ControllerSpec::Proposed(p) => {
                p.model_error
            }
            ControllerSpec::EtSmc(p) => p.model_error,
            ControllerSpec::EtAc(p) => p.model_error,
            ControllerSpec::Spatial(law) => law.model_error(),
            ControllerSpec::GravityCompensation { model_error } => *model_error,
            ControllerSpec::None => 0.0,
        };
        belief(&self.model, &self.spec.belief, me)
    }

    /// A fresh trigger rule for this scenario.
    pub fn trigger(&self) -> Box<dyn TriggerRule> {
        match &self.spec.trigger {
            TriggerSpec::Tt => Box::new(TimeTriggered),
            TriggerSpec::Lyapunov(p) => Box::new(Lyapunov::new(p.clone())),
            TriggerSpec::Dynamic(p) => Box::new(Dynamic::new(p.clone())),
            TriggerSpec::Fixed { m } => Box::new(Fixed { m: *m }),
            TriggerSpec::Relative { delta, m1 } => Box::new(Relative {
                delta: *delta,
                m1: *m1,
            }),
            TriggerSpec::Switching {
                delta,
                m1,
                m2,
                level,
            } => Box::new(Switching {
                delta: *delta,
                m1: *m1,
                m2: *m2,
                level: *level,
            }),
            TriggerSpec::StateError {
                rho,
                beta,
                lipschitz,
            } => {
                let dofs: Vec<usize> = match &self.spatial {
                    Some(s) => s.model.arms.iter().map(|a| a.dof()).collect(),
                    None => self.model.arms.iter().map(|a| a.dof()).collect(),
                };
                Box::new(StateError {
                    sigma: vec![rho * beta / lipschitz; dofs.len()],
                    dofs,
                })
            }
        }
    }

    /// A fresh controller→actuator channel for this scenario (seeded from the scenario seed).
    pub fn channel(&self) -> Box<dyn etcoop_net::Channel> {
        self.spec
            .network
            .build(self.spec.seed)
            .expect("validated in compile")
    }

    /// Fresh controller, trigger and channel for this scenario (replace any of them before
    /// [`Compiled::simulation_with`] to run a custom block in this scenario's loop).
    pub fn blocks(&self) -> etcoop_sim::Blocks {
        etcoop_sim::Blocks {
            controller: self.controller(),
            trigger: self.trigger(),
            channel: self.channel(),
        }
    }

    /// The scenario's loop, ready to step.
    pub fn simulation(&self) -> Result<etcoop_sim::Simulation, etcoop_sim::SimError> {
        self.simulation_with(self.blocks())
    }

    /// The scenario's loop with these blocks.
    pub fn simulation_with(
        &self,
        blocks: etcoop_sim::Blocks,
    ) -> Result<etcoop_sim::Simulation, etcoop_sim::SimError> {
        etcoop_sim::Simulation::new(self.run.clone(), self.plant_kind(), blocks)
    }

    /// The metrics of a finished run, added to its summary (transient window 2 s, or half the
    /// run if shorter).
    pub fn add_metrics(&self, out: &mut etcoop_sim::RunOutput, comm: &etcoop_sim::CommStats) {
        let window = 2.0f64.min(self.run.duration / 2.0);
        out.summary.metrics = Some(etcoop_sim::metrics::compute(
            &out.trace,
            self.run.sample_time,
            window,
            comm.payload_bits,
            20,
        ));
    }

    /// Run the scenario once to the end: the summary carries the communication counters, the
    /// channel statistics and the metrics ([`Compiled::add_metrics`]).
    pub fn run(
        &self,
    ) -> Result<(etcoop_sim::RunOutput, etcoop_sim::CommStats), etcoop_sim::SimError> {
        let mut sim = self.simulation()?;
        sim.run();
        let (mut out, comm) = sim.finish();
        self.add_metrics(&mut out, &comm);
        Ok((out, comm))
    }
}
