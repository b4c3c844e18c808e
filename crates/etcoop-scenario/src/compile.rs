//! Spec → runnable scenario. All validation happens here, once (style.md §2).
use crate::error::ScenarioError;
use crate::spec::{ControllerSpec, ScenarioSpec};
use etcoop_model::{ArmModel, Grasp, Link, ModelError, ObjectModel, SystemModel};
use etcoop_sim::controllers::gravity_compensation::GravityCompensation;
use etcoop_sim::controllers::passive::Passive;
use etcoop_sim::controllers::Controller;
use etcoop_sim::disturbance::Disturbance;
use etcoop_sim::plant::{DivergenceLimits, Plant};
use etcoop_sim::RunConfig;

/// A validated scenario, ready to run.
#[derive(Clone, Debug)]
pub struct Compiled {
    /// The spec it came from (after overrides).
    pub spec: ScenarioSpec,
    /// The true system.
    pub model: SystemModel,
    /// Timing and initial state.
    pub run: RunConfig,
    /// Divergence limits.
    pub limits: DivergenceLimits,
}

fn field(field: impl Into<String>, message: impl Into<String>) -> ScenarioError {
    ScenarioError::Field { origin: String::new(), field: field.into(), message: message.into() }
}

fn positive(name: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(field(name, format!("must be positive and finite, got {v}")))
    }
}

fn finite(name: &str, vs: &[f64]) -> Result<(), ScenarioError> {
    for (i, v) in vs.iter().enumerate() {
        if !v.is_finite() {
            return Err(field(format!("{name}[{i}]"), format!("must be finite, got {v}")));
        }
    }
    Ok(())
}

fn model_error(e: ModelError) -> ScenarioError {
    match e {
        ModelError::InvalidParameter { field: f, reason, value } => field(f, format!("{reason}, got {value}")),
        ModelError::Unreachable { arm, .. } => field(format!("object.initial_pose (arm {})", arm + 1), e.to_string()),
        ModelError::Singular { arm, .. } => field(format!("object.initial_pose (arm {})", arm + 1), e.to_string()),
        other => field("(model)", other.to_string()),
    }
}

/// Validate and compile a spec.
pub fn compile(spec: ScenarioSpec) -> Result<Compiled, ScenarioError> {
    positive("duration", spec.duration)?;
    positive("sample_time", spec.sample_time)?;
    positive("plant_step", spec.plant_step)?;
    if spec.plant_step > spec.sample_time {
        return Err(field("plant_step", format!("must not exceed sample_time ({}), got {}", spec.sample_time, spec.plant_step)));
    }
    if spec.duration / spec.sample_time > 1e7 {
        return Err(field("duration", "more than 1e7 samples: shorten the run or increase sample_time"));
    }
    finite("object.initial_pose", &spec.object.initial_pose)?;
    finite("object.initial_velocity", &spec.object.initial_velocity)?;
    if spec.arms.is_empty() {
        return Err(field("arms", "at least one arm is needed"));
    }
    let arms: Vec<ArmModel> = spec
        .arms
        .iter()
        .enumerate()
        .map(|(i, a)| ArmModel {
            name: if a.name.is_empty() { format!("arm{}", i + 1) } else { a.name.clone() },
            base: a.base,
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
                })
                .collect(),
            tool_offset: a.tool_offset.unwrap_or([a.links.last().map(|l| l.length).unwrap_or(0.0), 0.0]),
            tool_angle: a.tool_angle,
            elbow: a.elbow,
        })
        .collect();
    let grasps = spec.arms.iter().map(|a| Grasp { point: a.grasp.point, angle: a.grasp.angle }).collect();
    let model = SystemModel {
        arms,
        object: ObjectModel {
            mass: spec.object.mass,
            inertia: spec.object.inertia,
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
            return Err(field(format!("arms[{i}].links"), format!("planar arms need 3 links for closed-form IK, got {}", a.dof())));
        }
    }
    if let Disturbance::Paper { scale } = spec.disturbance {
        if !scale.is_finite() {
            return Err(field("disturbance.scale", format!("must be finite, got {scale}")));
        }
    }
    // Start configuration: reachable and non-singular.
    model.grasp_configuration(spec.object.initial_pose).map_err(model_error)?;
    let p = &spec.plant;
    let limits = DivergenceLimits {
        max_constraint_error: p.max_constraint_error,
        max_object_excursion: p.max_object_excursion,
        max_joint_speed: p.max_joint_speed,
        min_sigma: p.min_sigma,
    };
    for (n, v) in [
        ("plant.max_constraint_error", limits.max_constraint_error),
        ("plant.max_object_excursion", limits.max_object_excursion),
        ("plant.max_joint_speed", limits.max_joint_speed),
        ("plant.min_sigma", limits.min_sigma),
    ] {
        positive(n, v)?;
    }
    check_controller(&spec.controller)?;
    let run = RunConfig {
        scenario: spec.name.clone(),
        duration: spec.duration,
        sample_time: spec.sample_time,
        plant_step: spec.plant_step,
        x0: spec.object.initial_pose,
        v0: spec.object.initial_velocity,
        reference: spec.reference.clone(),
    };
    Ok(Compiled { spec, model, run, limits })
}

fn check_controller(c: &ControllerSpec) -> Result<(), ScenarioError> {
    match c {
        ControllerSpec::None => Ok(()),
        ControllerSpec::GravityCompensation { model_error } => {
            if !model_error.is_finite() || *model_error <= -1.0 {
                return Err(field("controller.model_error", format!("must be finite and > -1, got {model_error}")));
            }
            Ok(())
        }
    }
}

/// The controller's belief of the system: masses and inertias (links, rotors, object) scaled by
/// `1 + model_error`; geometry exact.
pub fn belief(model: &SystemModel, model_error: f64) -> SystemModel {
    let s = 1.0 + model_error;
    let mut b = model.clone();
    for a in &mut b.arms {
        for l in &mut a.links {
            l.mass *= s;
            l.inertia *= s;
            l.rotor_inertia *= s;
        }
    }
    b.object.mass *= s;
    b.object.inertia *= s;
    b
}

impl Compiled {
    /// A fresh plant for this scenario.
    pub fn plant(&self) -> Plant {
        Plant::new(self.model.clone(), self.spec.disturbance.clone(), self.limits.clone())
    }

    /// A fresh controller for this scenario.
    pub fn controller(&self) -> Box<dyn Controller> {
        match &self.spec.controller {
            ControllerSpec::None => Box::new(Passive),
            ControllerSpec::GravityCompensation { model_error } => {
                Box::new(GravityCompensation::new(belief(&self.model, *model_error)))
            }
        }
    }
}
