//! Spatial scenarios: arms with `preset = "scorbot-er-vplus"` or `urdf = "file.urdf"`, a 6-DOF
//! object, 6-D grasps (docs/scenarios.md, "Spatial scenarios"). A scenario is spatial when any
//! arm is; then every arm must be, and the planar-only fields must be absent (and vice versa).
//! Validation happens here, once, with the field paths of the file.
use crate::check::{above_minus_one, finite, non_negative, positive};
use crate::compiled::Compiled;
pub use crate::compiled::{RapierOptions, SpatialScenario};
use crate::error::ScenarioError;
use crate::sections::{
    check_belief, check_disturbance, check_interference, check_noise, check_reference,
    check_trigger, check_trigger_signals, plant_limits,
};
pub use crate::spec::{is_spatial, no_planar_links, removed_fields, SPATIAL_PRESETS};
use crate::spec::{
    ArmSpec, BeliefSpec, ControllerSpec, Engine, Evaluation, PlantSpec, RapierSpec, ScenarioSpec,
    SpatialControllerSpec,
};
use crate::validate::field;
use etcoop_model::spatial::presets::scorbot_er_vplus;
use etcoop_model::spatial::se3::{rpy_to_rotation, Mat3, Pose, Vec3};
use etcoop_model::spatial::{SpatialArm, SpatialGrasp, SpatialObject, SpatialSystem};
use etcoop_model::{ModelError, ObjectModel, SystemModel};
use etcoop_sim::controllers::object_space::ForceLoopParams;
use etcoop_sim::controllers::spatial_backstepping::{
    SpatialAdaptationParams, SpatialBacksteppingParams, SpatialMode,
};
use etcoop_sim::disturbance::Disturbance;
use etcoop_sim::spatial_plant::{JointServo, SpatialPlant, SpatialStart};
use etcoop_sim::RunConfig;

/// The values of `plant.engine` this build runs (`rapier` only with the cargo feature `rapier`).
pub const ENGINES: &[&str] = if cfg!(feature = "rapier") {
    &["exact", "rapier"]
} else {
    &["exact"]
};

/// The engine options of `[plant]`: `Some` for `engine = "rapier"` (its `[plant.rapier]` table,
/// defaults where absent, validated with field paths); `[plant.rapier]` without that engine is an
/// error, and so is `engine = "rapier"` in a build without the feature `rapier`.
pub fn rapier_options(p: &PlantSpec) -> Result<Option<RapierOptions>, ScenarioError> {
    match (p.engine, &p.rapier) {
        (Engine::Exact, None) => Ok(None),
        (Engine::Exact, Some(_)) => Err(field(
            "plant.rapier",
            "engine options for plant.engine = \"rapier\"; remove them or set the engine",
        )),
        (Engine::Rapier, r) => rapier_engine(&r.clone().unwrap_or_default()).map(Some),
    }
}

#[cfg(feature = "rapier")]
fn rapier_engine(r: &RapierSpec) -> Result<RapierOptions, ScenarioError> {
    use crate::spec::RapierWeld;
    use etcoop_rapier::{RapierError, Weld};
    let o = RapierOptions {
        dt: r.dt,
        solver_iterations: r.solver_iterations,
        pgs_iterations: r.pgs_iterations,
        weld: match r.weld {
            RapierWeld::Multibody => Weld::Multibody,
            RapierWeld::Impulse => Weld::Impulse,
        },
    };
    o.validate("plant.rapier").map_err(|e| match e {
        RapierError::InvalidOption {
            field: f,
            reason,
            value,
        } => field(f, format!("{reason}, got {value}")),
        other => field("plant.rapier", other.to_string()),
    })?;
    Ok(o)
}

#[cfg(not(feature = "rapier"))]
fn rapier_engine(_: &RapierSpec) -> Result<RapierOptions, ScenarioError> {
    Err(field(
        "plant.engine",
        "`rapier` is not in this build: etcoop-scenario was built without its cargo feature \
         `rapier` (the etcoop CLI and the Python package turn it on by default); use `exact`, \
         or build with `--features rapier`",
    ))
}

fn absent(present: bool, path: String, kind: &str) -> Result<(), ScenarioError> {
    if present {
        Err(field(
            path,
            format!("is a {kind} field; remove it (see docs/scenarios.md)"),
        ))
    } else {
        Ok(())
    }
}

fn required<T: Copy>(v: Option<T>, path: &str, what: &str) -> Result<T, ScenarioError> {
    v.ok_or_else(|| field(path, format!("is required for {what}")))
}

/// A planar scenario has its planar fields and none of the spatial ones.
pub fn require_planar(spec: &ScenarioSpec) -> Result<(), ScenarioError> {
    let o = &spec.object;
    required(o.inertia, "object.inertia", "a planar object")?;
    required(o.initial_pose, "object.initial_pose", "a planar object")?;
    for (n, p) in [
        ("inertia_diagonal", o.inertia_diagonal.is_some()),
        ("inertia_products", o.inertia_products.is_some()),
        ("size", o.size.is_some()),
        ("initial_position", o.initial_position.is_some()),
        ("initial_rpy", o.initial_rpy.is_some()),
        ("initial_twist", o.initial_twist.is_some()),
    ] {
        absent(p, format!("object.{n}"), "spatial (3-D object)")?;
    }
    for (i, a) in spec.arms.iter().enumerate() {
        let pre = format!("arms[{i}]");
        required(a.base, &format!("{pre}.base"), "a planar arm")?;
        required(a.elbow, &format!("{pre}.elbow"), "a planar arm")?;
        required(
            a.grasp.point,
            &format!("{pre}.grasp.point"),
            "a planar grasp",
        )?;
        for (n, p) in [
            ("base_position", a.base_position.is_some()),
            ("base_rpy", a.base_rpy.is_some()),
            ("q_guess", a.q_guess.is_some()),
            ("effort_limits", a.effort_limits.is_some()),
            ("friction", a.friction.is_some()),
            ("coulomb", a.coulomb.is_some()),
            ("coulomb_velocity", a.coulomb_velocity.is_some()),
            ("tool_frame", a.tool_frame.is_some()),
            ("grasp.position", a.grasp.position.is_some()),
            ("grasp.rpy", a.grasp.rpy.is_some()),
        ] {
            absent(p, format!("{pre}.{n}"), "spatial-arm")?;
        }
    }
    Ok(())
}

/// The fields the start configuration of spatial arm `i` depends on.
fn depends_on(i: usize) -> String {
    let a = format!("arms[{i}]");
    format!(
        "it depends on object.initial_position, object.initial_rpy, {a}.base_position, \
         {a}.base_rpy, {a}.q_guess, {a}.grasp.position, {a}.grasp.rpy, {a}.preset, {a}.urdf"
    )
}

fn model_error(e: ModelError) -> ScenarioError {
    match e {
        ModelError::InvalidParameter {
            field: f,
            reason,
            value,
        } => {
            // The model names its tensor `object.inertia`; the file has its two parts.
            let f = if f == "object.inertia" {
                "object.inertia_diagonal (with object.inertia_products)".to_string()
            } else {
                f
            };
            field(f, format!("{reason}, got {value}"))
        }
        other => field("(model)", other.to_string()),
    }
}

/// The text of the URDF file at `path`, reading at most one byte beyond
/// [`MAX_URDF_BYTES`](etcoop_model::spatial::urdf_import::MAX_URDF_BYTES) whatever the file is
/// (a regular file, a pipe, a device such as `/dev/zero`); the error names the path.
fn read_urdf(path: &str) -> Result<String, String> {
    use etcoop_model::spatial::urdf_import::MAX_URDF_BYTES;
    use std::io::Read;
    let cannot = |e: std::io::Error| format!("cannot read `{path}`: {e}");
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .map_err(cannot)?
        .take(MAX_URDF_BYTES as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if bytes.len() > MAX_URDF_BYTES {
        return Err(format!(
            "`{path}` is larger than the URDF size limit of {MAX_URDF_BYTES} bytes"
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "`{path}` is not UTF-8 (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        )
    })
}

fn build_arm(i: usize, a: &ArmSpec) -> Result<SpatialArm, ScenarioError> {
    let pre = format!("arms[{i}]");
    let name = if a.name.is_empty() {
        format!("arm{}", i + 1)
    } else {
        a.name.clone()
    };
    let position = required(
        a.base_position,
        &format!("{pre}.base_position"),
        "a spatial arm",
    )?;
    finite(&format!("{pre}.base_position"), &position)?;
    let rpy = a.base_rpy.unwrap_or([0.0; 3]);
    finite(&format!("{pre}.base_rpy"), &rpy)?;
    let base = Pose::new(
        rpy_to_rotation(rpy),
        Vec3::new(position[0], position[1], position[2]),
    );
    let mut arm = match (&a.urdf, a.preset.as_deref()) {
        (Some(_), Some(p)) => {
            return Err(field(
                format!("{pre}.preset"),
                format!("`{p}` and `urdf` exclude each other: give one"),
            ))
        }
        (Some(path), None) => {
            let text = read_urdf(path).map_err(|m| field(format!("{pre}.urdf"), m))?;
            let tool = a.tool_frame.as_deref().unwrap_or("tool");
            etcoop_model::spatial::urdf_import::arm_from_urdf(&text, &name, tool, base)
                .map_err(|e| field(format!("{pre}.urdf"), format!("`{path}`: {e}")))?
        }
        (None, Some("scorbot-er-vplus")) => {
            if a.tool_frame.as_deref().is_some_and(|t| t != "tool") {
                return Err(field(
                    format!("{pre}.tool_frame"),
                    "the scorbot-er-vplus preset's tool frame is `tool`",
                ));
            }
            scorbot_er_vplus(&name, base)
        }
        (None, p) => {
            return Err(field(
                format!("{pre}.preset"),
                format!(
                    "a spatial scenario needs spatial arms (preset = \"scorbot-er-vplus\" or urdf = \"file.urdf\"), got {}",
                    p.map(|p| format!("`{p}`")).unwrap_or_else(|| "none".into())
                ),
            ))
        }
    };
    let dof = arm.dof();
    let per_joint = |name: &str, v: &Option<Vec<f64>>| -> Result<Option<Vec<f64>>, ScenarioError> {
        match v {
            Some(e) if e.len() != dof => Err(field(
                format!("{pre}.{name}"),
                format!("needs {dof} values (one per joint), got {}", e.len()),
            )),
            _ => Ok(v.clone()),
        }
    };
    if let Some(e) = per_joint("effort_limits", &a.effort_limits)? {
        for (j, v) in e.iter().enumerate() {
            positive(format!("{pre}.effort_limits[{j}]"), *v)?;
            arm.bodies[j].effort_limit = Some(*v);
        }
    }
    // Joint friction: the same three parameters as a planar link's, per joint.
    if let Some(e) = per_joint("friction", &a.friction)? {
        for (j, v) in e.iter().enumerate() {
            non_negative(format!("{pre}.friction[{j}]"), *v)?;
            arm.bodies[j].friction = *v;
        }
    }
    if let Some(e) = per_joint("coulomb", &a.coulomb)? {
        for (j, v) in e.iter().enumerate() {
            non_negative(format!("{pre}.coulomb[{j}]"), *v)?;
            arm.bodies[j].coulomb = *v;
        }
    }
    if let Some(e) = per_joint("coulomb_velocity", &a.coulomb_velocity)? {
        for (j, v) in e.iter().enumerate() {
            positive(format!("{pre}.coulomb_velocity[{j}]"), *v)?;
            arm.bodies[j].coulomb_velocity = *v;
        }
    }
    Ok(arm)
}

/// Validate and compile a spatial scenario.
pub fn compile_spatial(spec: ScenarioSpec) -> Result<Compiled, ScenarioError> {
    let o = &spec.object;
    for (n, p) in [
        ("inertia", o.inertia.is_some()),
        ("initial_pose", o.initial_pose.is_some()),
        ("initial_velocity", o.initial_velocity != [0.0; 3]),
    ] {
        absent(p, format!("object.{n}"), "planar-object")?;
    }
    for (i, a) in spec.arms.iter().enumerate() {
        let pre = format!("arms[{i}]");
        if !a.name.is_empty() {
            crate::check::name(&format!("{pre}.name"), &a.name)?;
        }
        for (n, p) in [
            ("base", a.base.is_some()),
            ("base_angle", a.base_angle != 0.0),
            ("elbow", a.elbow.is_some()),
            ("tool_offset", a.tool_offset.is_some()),
            ("tool_angle", a.tool_angle != 0.0),
            ("links", !a.links.is_empty()),
            ("grasp.point", a.grasp.point.is_some()),
            ("grasp.angle", a.grasp.angle != 0.0),
        ] {
            absent(p, format!("{pre}.{n}"), "planar-arm")?;
        }
    }
    if spec.arms.len() > crate::validate::MAX_ARMS {
        return Err(field(
            "arms",
            format!(
                "{} arms exceed the limit of {}",
                spec.arms.len(),
                crate::validate::MAX_ARMS
            ),
        ));
    }
    let arms = spec
        .arms
        .iter()
        .enumerate()
        .map(|(i, a)| build_arm(i, a))
        .collect::<Result<Vec<_>, _>>()?;
    let mut grasps = Vec::new();
    for (i, a) in spec.arms.iter().enumerate() {
        let pre = format!("arms[{i}].grasp");
        let p = required(
            a.grasp.position,
            &format!("{pre}.position"),
            "a spatial grasp",
        )?;
        finite(&format!("{pre}.position"), &p)?;
        let r = a.grasp.rpy.unwrap_or([0.0; 3]);
        finite(&format!("{pre}.rpy"), &r)?;
        grasps.push(SpatialGrasp {
            offset: Pose::new(rpy_to_rotation(r), Vec3::new(p[0], p[1], p[2])),
        });
    }
    let d = required(
        o.inertia_diagonal,
        "object.inertia_diagonal",
        "a spatial object",
    )?;
    finite("object.inertia_diagonal", &d)?;
    let pr = o.inertia_products.unwrap_or([0.0; 3]);
    finite("object.inertia_products", &pr)?;
    let size = o.size.unwrap_or([o.length, 0.0, o.height]);
    let model = SpatialSystem {
        arms,
        object: SpatialObject {
            mass: o.mass,
            inertia: Mat3::new(d[0], pr[0], pr[1], pr[0], d[1], pr[2], pr[1], pr[2], d[2]),
            size,
        },
        grasps,
        gravity: spec.gravity,
        baumgarte_kp: spec.plant.baumgarte_kp,
        baumgarte_kd: spec.plant.baumgarte_kd,
    };
    model.validate().map_err(model_error)?;
    let pos = required(
        o.initial_position,
        "object.initial_position",
        "a spatial object",
    )?;
    finite("object.initial_position", &pos)?;
    let rpy = o.initial_rpy.unwrap_or([0.0; 3]);
    finite("object.initial_rpy", &rpy)?;
    let twist = o.initial_twist.unwrap_or([0.0; 6]);
    finite("object.initial_twist", &twist)?;
    let mut q_guess = Vec::with_capacity(model.n_joints());
    for (i, (a, arm)) in spec.arms.iter().zip(&model.arms).enumerate() {
        match &a.q_guess {
            Some(g) => {
                if g.len() != arm.dof() {
                    return Err(field(
                        format!("arms[{i}].q_guess"),
                        format!(
                            "needs {} values (one per joint), got {}",
                            arm.dof(),
                            g.len()
                        ),
                    ));
                }
                finite(&format!("arms[{i}].q_guess"), g)?;
                q_guess.extend_from_slice(g);
            }
            None => q_guess.extend(std::iter::repeat_n(0.0, arm.dof())),
        }
    }
    let start = SpatialStart {
        pose: Pose::new(rpy_to_rotation(rpy), Vec3::new(pos[0], pos[1], pos[2])),
        twist,
        q_guess,
    };
    let p = &spec.plant;
    let rapier = rapier_options(p)?;
    let limits = plant_limits(p)?;
    let dofs: Vec<usize> = model.arms.iter().map(|a| a.dof()).collect();
    check_disturbance(&spec.disturbance, &dofs)?;
    check_belief(&spec.belief)?;
    match &spec.controller {
        ControllerSpec::None => {}
        ControllerSpec::GravityCompensation { model_error } => {
            above_minus_one("controller.model_error", *model_error)?
        }
        ControllerSpec::Spatial(law) => check_law(law, &model)?,
        _ => {
            return Err(field(
                "controller.kind",
                "holds planar parameters; a spatial scenario reads its law with the spatial ones (load it from a scenario file)",
            ))
        }
    }
    check_trigger(&spec.trigger)?;
    check_noise(&spec.sensors.noise)?;
    spec.network.validate().map_err(|(f, m)| field(f, m))?;
    check_interference(&spec)?;
    // Start: reachable within the joint limits, non-singular, an admissible twist, and not
    // already beyond the joint-speed limit.
    let mut plant = SpatialPlant::new(
        model.clone(),
        Disturbance::None,
        limits.clone(),
        start.clone(),
    );
    let y = plant.initial_state().map_err(|e| {
        let arm = match &e {
            etcoop_sim::SimError::Singular { arm, .. } => Some(*arm),
            etcoop_sim::SimError::Model(ModelError::Unsupported(m)) => m
                .strip_prefix("arm ")
                .and_then(|r| r.split(':').next())
                .and_then(|n| n.parse::<usize>().ok())
                .map(|n| n - 1),
            _ => None,
        };
        match arm {
            Some(i) => field(
                format!("object.initial_position (arm {})", i + 1),
                format!("{e}; {}", depends_on(i)),
            ),
            None => field("object.initial_twist", e.to_string()),
        }
    })?;
    let nj = model.n_joints();
    if let Some(v) = y[nj..2 * nj]
        .iter()
        .map(|v| v.abs())
        .find(|v| v.is_nan() || *v > limits.max_joint_speed)
    {
        return Err(field(
            "object.initial_twist",
            format!(
                "needs a joint speed of {v:.3e} rad/s at the start, above plant.max_joint_speed = {}",
                limits.max_joint_speed
            ),
        ));
    }
    let r = start.pose.rotation;
    let x0 = [pos[0], pos[2], r[(2, 0)].atan2(r[(0, 0)])];
    let v0 = [twist[0], twist[2], -twist[4]];
    let run = RunConfig {
        scenario: spec.name.clone(),
        duration: spec.duration,
        sample_time: spec.sample_time,
        plant_step: spec.plant_step(),
        integrator: spec.plant.method(),
        x0,
        v0,
        reference: spec.reference.clone(),
        continuous: spec.trigger_evaluation == Evaluation::Continuous,
        trigger_reference: spec.trigger_reference,
        sensors: spec.sensors,
        seed: spec.seed,
        kernels: crate::sections::kernel_config(&spec)?,
    };
    let planar = SystemModel {
        arms: Vec::new(),
        object: ObjectModel {
            mass: o.mass,
            inertia: d[1],
            length: size[0],
            height: size[2],
        },
        grasps: Vec::new(),
        gravity: spec.gravity,
        baumgarte_kp: spec.plant.baumgarte_kp,
        baumgarte_kd: spec.plant.baumgarte_kd,
    };
    let c = Compiled {
        spec,
        model: planar,
        spatial: Some(SpatialScenario {
            model,
            start,
            rapier,
        }),
        run,
        limits,
        notes: Vec::new(),
    };
    check_reference(&c)?;
    check_trigger_signals(&c)?;
    Ok(c)
}

/// Validate the parameters of a 3-D backstepping law (field paths under `controller.`).
fn check_3d(p: &SpatialBacksteppingParams, model: &SpatialSystem) -> Result<(), ScenarioError> {
    for (n, v) in [("c1", p.c1), ("c2", p.c2)] {
        for (i, x) in v.iter().enumerate() {
            positive(format!("controller.{n}[{i}]"), *x)?;
        }
    }
    positive("controller.c3", p.c3)?;
    positive("controller.delta", p.delta)?;
    check_adaptation(&p.adaptation)?;
    for (n, v) in [
        ("kappa", p.kappa),
        ("damping_max", p.damping_max),
        ("servo_kp[0]", p.servo_kp[0]),
        ("servo_kp[1]", p.servo_kp[1]),
        ("servo_kd[0]", p.servo_kd[0]),
        ("servo_kd[1]", p.servo_kd[1]),
    ] {
        non_negative(format!("controller.{n}"), v)?;
    }
    check_common(p.roll_reference, p.model_error, &p.force, model)
}

/// Validate a spatial scenario's law (field paths under `controller.`).
fn check_law(law: &SpatialControllerSpec, model: &SpatialSystem) -> Result<(), ScenarioError> {
    match law {
        SpatialControllerSpec::Ab(p)
        | SpatialControllerSpec::Auab(p)
        | SpatialControllerSpec::Proposed(p) => check_3d(p, model),
        SpatialControllerSpec::EtSmc(p) => {
            let nmax = model.arms.iter().map(|a| a.dof()).max().unwrap_or(0);
            for (n, v) in [("c", &p.c), ("k", &p.k)] {
                if v.len() != 1 && model.arms.iter().any(|a| a.dof() != v.len()) {
                    return Err(field(
                        format!("controller.{n}"),
                        format!(
                            "needs one value for all joints or one per joint of an arm ({nmax}), got {}",
                            v.len()
                        ),
                    ));
                }
                for (i, x) in v.iter().enumerate() {
                    positive(format!("controller.{n}[{i}]"), *x)?;
                }
            }
            non_negative("controller.beta", p.beta)?;
            check_common(p.roll_reference, p.model_error, &p.force, model)
        }
        SpatialControllerSpec::EtAc(p) => {
            for (n, v) in [("lambda", p.lambda), ("k", p.k)] {
                for (i, x) in v.iter().enumerate() {
                    positive(format!("controller.{n}[{i}]"), *x)?;
                }
            }
            check_adaptation(&p.adaptation)?;
            check_common(p.roll_reference, p.model_error, &p.force, model)
        }
    }
}

/// The adaptation law's gains and box.
fn check_adaptation(a: &SpatialAdaptationParams) -> Result<(), ScenarioError> {
    for (n, v) in [
        ("adaptation.links", a.links),
        ("adaptation.payload", a.payload),
        ("adaptation.payload_inertia", a.payload_inertia),
        ("adaptation.payload_max[0]", a.payload_max[0]),
        ("adaptation.payload_max[1]", a.payload_max[1]),
    ] {
        non_negative(format!("controller.{n}"), v)?;
    }
    if !(a.bound.is_finite() && (0.0..=1.0).contains(&a.bound)) {
        return Err(field(
            "controller.adaptation.bound",
            format!("must be in [0, 1], got {}", a.bound),
        ));
    }
    Ok(())
}

/// What every spatial law shares: the regulated roll, the belief error, the force loop, arms
/// the task can drive.
fn check_common(
    roll_reference: f64,
    model_error: f64,
    force: &ForceLoopParams,
    model: &SpatialSystem,
) -> Result<(), ScenarioError> {
    finite("controller.roll_reference", &[roll_reference])?;
    above_minus_one("controller.model_error", model_error)?;
    non_negative("controller.force.kfp", force.kfp)?;
    non_negative("controller.force.kfi", force.kfi)?;
    let k6 = 6 * model.n_arms();
    if !force.desired.is_empty() && force.desired.len() != k6 {
        return Err(field(
            "controller.force.desired",
            format!(
                "needs {k6} values (6 per arm) or none, got {}",
                force.desired.len()
            ),
        ));
    }
    finite("controller.force.desired", &force.desired)?;
    if model.arms.iter().any(|a| a.dof() < 3 || a.dof() > 8) {
        return Err(field(
            "arms",
            "the task-space laws need arms with 3 to 8 joints (the wrist-servo mode holds the first and the last)",
        ));
    }
    Ok(())
}

/// The controller of a spatial scenario's controller section, with its model from `[belief]`
/// (and the law's `model_error`).
pub fn controller_3d(
    c: &ControllerSpec,
    model: &SpatialSystem,
    b: &BeliefSpec,
) -> Box<dyn etcoop_sim::controllers::Controller> {
    use etcoop_sim::controllers::adaptive_backstepping::Variant;
    use etcoop_sim::controllers::et_ac::EtAc;
    use etcoop_sim::controllers::et_smc::EtSmc;
    use etcoop_sim::controllers::gravity_compensation::GravityCompensation;
    use etcoop_sim::controllers::passive::Passive;
    use etcoop_sim::controllers::spatial_backstepping::SpatialBackstepping;
    let law = match c {
        ControllerSpec::Spatial(law) => law,
        ControllerSpec::GravityCompensation { model_error } => {
            return Box::new(GravityCompensation::spatial(belief_spatial(
                model,
                b,
                *model_error,
            )))
        }
        // compile_spatial admits no other kind.
        _ => return Box::new(Passive),
    };
    let belief = belief_spatial(model, b, law.model_error());
    match law {
        SpatialControllerSpec::Ab(p) => {
            Box::new(SpatialBackstepping::new(Variant::Ab, p.clone(), belief))
        }
        SpatialControllerSpec::Auab(p) => {
            Box::new(SpatialBackstepping::new(Variant::Auab, p.clone(), belief))
        }
        SpatialControllerSpec::Proposed(p) => Box::new(SpatialBackstepping::new(
            Variant::Proposed,
            p.clone(),
            belief,
        )),
        SpatialControllerSpec::EtSmc(p) => Box::new(EtSmc::spatial(p.clone(), belief)),
        SpatialControllerSpec::EtAc(p) => Box::new(EtAc::spatial(p.clone(), belief)),
    }
}

/// The local servos of a spatial scenario's plant: joints 1 and 5 of each arm (the first and the
/// last) when a 3-D law runs in the wrist-servo mode; none otherwise.
pub fn servos(c: &ControllerSpec, model: &SpatialSystem) -> Vec<Option<JointServo>> {
    let nj = model.n_joints();
    let p = match c {
        ControllerSpec::Spatial(
            SpatialControllerSpec::Ab(p)
            | SpatialControllerSpec::Auab(p)
            | SpatialControllerSpec::Proposed(p),
        ) if p.mode == SpatialMode::WristServo => p,
        _ => return vec![None; nj],
    };
    let mut out = Vec::with_capacity(nj);
    for a in &model.arms {
        let n = a.dof();
        for j in 0..n {
            out.push(if j == 0 {
                Some(JointServo {
                    kp: p.servo_kp[0],
                    kd: p.servo_kd[0],
                })
            } else if j + 1 == n {
                Some(JointServo {
                    kp: p.servo_kp[1],
                    kd: p.servo_kd[1],
                })
            } else {
                None
            });
        }
    }
    out
}

/// The controller's belief of a spatial system, as for the planar scenarios
/// ([`crate::compile::belief`]): the `[belief]` factors on the link masses, link inertias, rotor
/// inertias, the object's mass and inertia and the joints' friction, then masses and inertias
/// (links and object) × `1 + model_error`; geometry exact.
pub fn belief_spatial(model: &SpatialSystem, b: &BeliefSpec, model_error: f64) -> SpatialSystem {
    let s = 1.0 + model_error;
    let mut m = model.clone();
    for a in &mut m.arms {
        for l in &mut a.bodies {
            let fr = (&mut l.friction, &mut l.coulomb);
            crate::sections::scale_link(
                b,
                s,
                &mut l.mass,
                &mut l.inertia,
                &mut l.rotor_inertia,
                fr,
            );
        }
    }
    crate::sections::scale_object(b, s, &mut m.object.mass, &mut m.object.inertia);
    m
}

/// Make relative `arms[].urdf` paths relative to `dir` (the scenario file's directory).
pub fn resolve_urdf_paths(v: &mut toml::Value, dir: &std::path::Path) {
    let Some(arms) = v.get_mut("arms").and_then(|a| a.as_array_mut()) else {
        return;
    };
    for arm in arms {
        if let Some(toml::Value::String(p)) = arm.get_mut("urdf") {
            let path = std::path::Path::new(p.as_str());
            if path.is_relative() && !dir.as_os_str().is_empty() {
                *p = dir.join(path).to_string_lossy().into_owned();
            }
        }
    }
}
