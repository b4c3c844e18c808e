//! The checks of the sections both systems share (`[plant]` limits, `[sensors]`, `[network]`
//! interference, `[reference]`, `[trigger]`, `[belief]`, `[disturbance]`, `[kernels]`), used by
//! the planar builder (`compile.rs`) and the spatial one (`spatial.rs`).
use crate::check::{non_negative, positive, unit_open};
use crate::compiled::Compiled;
use crate::decode::FieldError;
use crate::error::ScenarioError;
use crate::spec::{BeliefSpec, ControllerSpec, Evaluation, ScenarioSpec, TriggerSpec};
use crate::validate::{field, MAX_INTERFERER_DECISIONS};
use etcoop_sim::disturbance::Disturbance;
use etcoop_sim::plant::DivergenceLimits;
use etcoop_sim::reference::Trajectory;

/// The fields the start configuration of arm `arm` depends on (named in coupled errors).
pub(crate) fn depends_on(arm: usize) -> String {
    let a = format!("arms[{arm}]");
    format!(
        "it depends on object.initial_pose, {a}.base, {a}.base_angle, {a}.links, {a}.tool_offset, \
         {a}.tool_angle, {a}.grasp.point, {a}.grasp.angle"
    )
}

/// Interference send decisions over the run are bounded (each one can queue a frame).
/// The divergence limits of `[plant]`, checked.
pub(crate) fn plant_limits(p: &crate::spec::PlantSpec) -> Result<DivergenceLimits, ScenarioError> {
    positive("plant.max_constraint_error", p.max_constraint_error)?;
    positive("plant.max_object_excursion", p.max_object_excursion)?;
    positive("plant.max_joint_speed", p.max_joint_speed)?;
    non_negative("plant.min_sigma", p.min_sigma)?;
    Ok(DivergenceLimits {
        max_constraint_error: p.max_constraint_error,
        max_object_excursion: p.max_object_excursion,
        max_joint_speed: p.max_joint_speed,
        min_sigma: p.min_sigma,
    })
}

/// `[sensors.noise]`: non-negative finite standard deviations.
pub(crate) fn check_noise(n: &etcoop_sim::sensors::SensorNoise) -> Result<(), ScenarioError> {
    for (name, v) in [
        ("q", n.q),
        ("qd", n.qd),
        ("pose", n.pose),
        ("twist", n.twist),
        ("wrench", n.wrench),
    ] {
        if !v.is_finite() || v < 0.0 {
            return Err(field(
                format!("sensors.noise.{name}"),
                format!("must be a non-negative finite standard deviation, got {v}"),
            ));
        }
    }
    Ok(())
}

pub(crate) fn check_interference(spec: &ScenarioSpec) -> Result<(), ScenarioError> {
    if let crate::network::NetworkSpec::Wlan(w) = &spec.network {
        let decisions: f64 = w.interferers.iter().map(|i| spec.duration / i.period).sum();
        if decisions > MAX_INTERFERER_DECISIONS {
            return Err(field(
                "network.interferers",
                format!(
                    "{decisions:.3e} interference send decisions (duration / period, summed) exceed the limit of {MAX_INTERFERER_DECISIONS:e}: increase the periods"
                ),
            ));
        }
    }
    Ok(())
}

/// Controllers that track the reference: it must be sampled well (Nyquist) and stay within
/// every arm's reach and within `plant.max_object_excursion` of the start.
pub(crate) fn check_reference(c: &Compiled) -> Result<(), ScenarioError> {
    let tracks = !matches!(
        c.spec.controller,
        ControllerSpec::None | ControllerSpec::GravityCompensation { .. }
    );
    let Some(r) = &c.spec.reference else {
        if tracks {
            return Err(field(
                "reference",
                format!(
                    "controller `{}` tracks a reference: the scenario needs a [reference] section (docs/scenarios.md)",
                    c.controller().name()
                ),
            ));
        }
        return Ok(());
    };
    if let Trajectory::Lemniscate { rate, .. } = r {
        // z_d has frequency 2ω.
        let nyquist = std::f64::consts::PI / (2.0 * c.spec.sample_time);
        if rate.abs() >= nyquist {
            return Err(field(
                "reference.rate",
                format!(
                    "|rate| must be below pi / (2 sample_time) = {nyquist:.4} rad/s (z_d has frequency 2 rate), got {rate}"
                ),
            ));
        }
    }
    if !tracks {
        return Ok(());
    }
    let n = (c.run.duration / c.run.sample_time).round() as usize;
    let stride = n.div_ceil(10_000).max(1);
    let x0 = c.run.x0;
    for k in (0..=n).step_by(stride) {
        let t = k as f64 * c.run.sample_time;
        let x = r.eval(t).x;
        let ex = ((x[0] - x0[0]).powi(2) + (x[1] - x0[1]).powi(2)).sqrt();
        if ex > c.limits.max_object_excursion {
            return Err(field(
                "reference",
                format!(
                    "the desired pose at t = {t} s is {ex:.3e} m from the start, beyond plant.max_object_excursion = {}; it depends on object.initial_pose, {REFERENCE_FIELDS}",
                    c.limits.max_object_excursion
                ),
            ));
        }
        for (i, (arm, g)) in c.model.arms.iter().zip(&c.model.grasps).enumerate() {
            let target = etcoop_model::algorithms::grasp_map::grasp_pose(x, g);
            if let Err(e) =
                etcoop_model::algorithms::inverse_kinematics::inverse_kinematics_3r(arm, i, target)
            {
                return Err(field(
                    "reference",
                    format!(
                        "the desired pose {x:?} at t = {t} s is out of reach of arm {}: {e}; {} and {REFERENCE_FIELDS}",
                        i + 1,
                        depends_on(i)
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The fields of `[reference]` (named in coupled errors).
const REFERENCE_FIELDS: &str =
    "reference.center, reference.amplitude, reference.rate, reference.phi, reference.pose";

/// Rules that read the controller's Lyapunov signals need a controller that exposes them.
pub(crate) fn check_trigger_signals(c: &Compiled) -> Result<(), ScenarioError> {
    if matches!(
        c.spec.trigger,
        TriggerSpec::Lyapunov(_) | TriggerSpec::Dynamic(_)
    ) && c.controller().signals().is_none()
    {
        return Err(field(
            "trigger.kind",
            format!(
                "`{}` needs a controller that exposes its Lyapunov signals (proposed, ab, auab, et-smc, et-ac), got controller.kind = `{}`",
                c.trigger().name(),
                c.controller().name()
            ),
        ));
    }
    Ok(())
}

pub(crate) fn check_belief(b: &BeliefSpec) -> Result<(), ScenarioError> {
    for (n, v) in [
        ("belief.link_mass", b.link_mass),
        ("belief.link_inertia", b.link_inertia),
        ("belief.rotor_inertia", b.rotor_inertia),
        ("belief.object_mass", b.object_mass),
        ("belief.object_inertia", b.object_inertia),
        ("belief.friction", b.friction),
    ] {
        non_negative(n, v)?;
    }
    Ok(())
}

pub(crate) fn check_trigger(t: &TriggerSpec) -> Result<(), FieldError> {
    let nonneg = |n: &str, v: f64| non_negative(format!("trigger.{n}"), v);
    let unit = |n: &str, v: f64| unit_open(format!("trigger.{n}"), v);
    match t {
        TriggerSpec::Tt => Ok(()),
        TriggerSpec::Lyapunov(p) => {
            unit("xi", p.xi)?;
            nonneg("epsilon", p.epsilon)?;
            nonneg("xi_f", p.xi_f)?;
            nonneg("epsilon_f", p.epsilon_f)
        }
        TriggerSpec::Dynamic(p) => {
            unit("xi", p.base.xi)?;
            nonneg("epsilon", p.base.epsilon)?;
            nonneg("xi_f", p.base.xi_f)?;
            nonneg("epsilon_f", p.base.epsilon_f)?;
            positive("trigger.lambda", p.lambda)?;
            positive("trigger.theta", p.theta)?;
            nonneg("nu0", p.nu0)
        }
        TriggerSpec::Fixed { m } => positive("trigger.m", *m),
        TriggerSpec::Relative { delta, m1 } => {
            unit("delta", *delta)?;
            positive("trigger.m1", *m1)
        }
        TriggerSpec::Switching {
            delta,
            m1,
            m2,
            level,
        } => {
            unit("delta", *delta)?;
            positive("trigger.m1", *m1)?;
            positive("trigger.m2", *m2)?;
            positive("trigger.level", *level)
        }
        TriggerSpec::StateError {
            rho,
            beta,
            lipschitz,
        } => {
            unit("rho", *rho)?;
            positive("trigger.beta", *beta)?;
            positive("trigger.lipschitz", *lipschitz)
        }
    }
}

/// The `[disturbance]` section, planar or spatial: a finite scale, and the profile's joints
/// distinct and present in every arm (`dofs`: joints per arm).
pub(crate) fn check_disturbance(d: &Disturbance, dofs: &[usize]) -> Result<(), ScenarioError> {
    let Disturbance::Paper { scale, joints } = d else {
        return Ok(());
    };
    if !scale.is_finite() {
        return Err(field(
            "disturbance.scale",
            format!("must be finite, got {scale}"),
        ));
    }
    let n = dofs.iter().copied().min().unwrap_or(0);
    for (c, &j) in joints.iter().enumerate() {
        if !(1..=n).contains(&j) {
            return Err(field(
                format!("disturbance.joints[{c}]"),
                format!("must be a joint of every arm, 1 to {n}, got {j}"),
            ));
        }
        if joints[..c].contains(&j) {
            return Err(field(
                format!("disturbance.joints[{c}]"),
                format!("joint {j} is listed twice"),
            ));
        }
    }
    Ok(())
}

/// One link's `[belief]` factors, planar or spatial (the inertia a number or a tensor): mass,
/// inertia and rotor inertia × their factor × `s = 1 + model_error`; viscous and Coulomb
/// friction × the friction factor.
pub(crate) fn scale_link<I: std::ops::MulAssign<f64>>(
    b: &BeliefSpec,
    s: f64,
    mass: &mut f64,
    inertia: &mut I,
    rotor_inertia: &mut f64,
    (friction, coulomb): (&mut f64, &mut f64),
) {
    *mass *= b.link_mass * s;
    *inertia *= b.link_inertia * s;
    *rotor_inertia *= b.rotor_inertia * s;
    *friction *= b.friction;
    *coulomb *= b.friction;
}

/// The object's `[belief]` factors × `s = 1 + model_error`, planar or spatial.
pub(crate) fn scale_object<I: std::ops::MulAssign<f64>>(
    b: &BeliefSpec,
    s: f64,
    mass: &mut f64,
    inertia: &mut I,
) {
    *mass *= b.object_mass * s;
    *inertia *= b.object_inertia * s;
}

/// The run's kernel configuration from a scenario (`None` without `[kernels]`), validated:
/// continuous evaluation is refused, and every field is checked ([`KernelsSpec::validate`](crate::kernels::KernelsSpec::validate)).
pub(crate) fn kernel_config(
    spec: &ScenarioSpec,
) -> Result<Option<etcoop_sim::kernels::KernelConfig>, ScenarioError> {
    let field = |(field, message): FieldError| ScenarioError::Field {
        origin: String::new(),
        field,
        message,
    };
    let Some(k) = &spec.kernels else {
        return Ok(None);
    };
    if spec.trigger_evaluation == Evaluation::Continuous {
        return Err(field((
            "trigger_evaluation".into(),
            "must be \"periodic\" with [kernels]: the controller runs when its task runs".into(),
        )));
    }
    let networked = spec.sensors.link == etcoop_sim::sensors::SensorLink::Network;
    k.validate(spec.sample_time, spec.duration, networked)
        .map_err(field)?;
    Ok(Some(k.resolve(spec.sample_time)))
}
