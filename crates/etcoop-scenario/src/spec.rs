//! Scenario spec types: what a scenario file says, field for field (docs/scenarios.md).
//! Every struct denies unknown fields. Defaults are those of the paper's study.
use crate::decode::{self, params, Kinds};
pub use crate::network::JITTER_KINDS;
use etcoop_model::Elbow;
use etcoop_sim::controllers::adaptive_backstepping::BacksteppingParams;
use etcoop_sim::disturbance::Disturbance;
use etcoop_sim::reference::Trajectory;
use serde::Deserialize;

/// A whole scenario file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// Scenario name (reports, summary).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Gravity along −z, m/s².
    #[serde(default = "default_gravity")]
    pub gravity: f64,
    /// Run duration, s.
    pub duration: f64,
    /// Controller sample period, s.
    #[serde(default = "default_sample")]
    pub sample_time: f64,
    /// Maximum step of the plant integrator, s; omitted: the default step policy
    /// ([`ScenarioSpec::plant_step`]).
    #[serde(default)]
    pub plant_step: Option<f64>,
    /// Seed of every random stream of the run: any 64-bit value. TOML integers are signed, so
    /// a negative one is taken as its two's complement (`-1` is `u64::MAX`).
    #[serde(default = "default_seed", deserialize_with = "seed")]
    pub seed: u64,
    /// Plant numerics.
    #[serde(default)]
    pub plant: PlantSpec,
    /// The held object and its initial state.
    pub object: ObjectSpec,
    /// The arms (one grasp each).
    pub arms: Vec<ArmSpec>,
    /// Joint disturbance.
    #[serde(default = "default_disturbance")]
    pub disturbance: Disturbance,
    /// Desired object trajectory (optional).
    #[serde(default)]
    pub reference: Option<Trajectory>,
    /// The controller.
    pub controller: ControllerSpec,
    /// The event-triggering rule (default: time-triggered).
    #[serde(default = "default_trigger")]
    pub trigger: TriggerSpec,
    /// Evaluate controller and trigger at every plant step (`continuous`) or every sample
    /// (`periodic`, the default).
    #[serde(default)]
    pub trigger_evaluation: Evaluation,
    /// What the trigger's error `e_m = τ_a − τ̄` compares against: `applied` (default; the
    /// actuator's held command, reported with the sensor data) or `sent`.
    #[serde(default)]
    pub trigger_reference: etcoop_sim::config::TriggerReference,
    /// Sensor noise and the sensor→controller link (default: exact, ideal).
    #[serde(default)]
    pub sensors: etcoop_sim::sensors::SensorConfig,
    /// The controller→actuator channel (default: ideal).
    #[serde(default)]
    pub network: crate::network::NetworkSpec,
    /// TrueTime-class node kernels (default: none, the sampled loop).
    #[serde(default)]
    pub kernels: Option<crate::kernels::KernelsSpec>,
    /// What every model-based controller believes about the system (default: exact).
    #[serde(default)]
    pub belief: BeliefSpec,
}

/// The controllers' belief of the system, as factors on the plant's values (`[belief]`): every
/// model-based controller (the backstepping family, ET-SMC, ET-AC, gravity compensation) takes
/// its model from the same belief; geometry is exact.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct BeliefSpec {
    /// Factor on every link mass.
    pub link_mass: f64,
    /// Factor on every link inertia about its centre of mass.
    pub link_inertia: f64,
    /// Factor on every rotor inertia.
    pub rotor_inertia: f64,
    /// Factor on the object's mass (0: the payload is unknown).
    pub object_mass: f64,
    /// Factor on the object's inertia.
    pub object_inertia: f64,
    /// Factor on the joints' viscous and Coulomb friction (0: unmodelled).
    pub friction: f64,
}

impl Default for BeliefSpec {
    fn default() -> Self {
        BeliefSpec {
            link_mass: 1.0,
            link_inertia: 1.0,
            rotor_inertia: 1.0,
            object_mass: 1.0,
            object_inertia: 1.0,
            friction: 1.0,
        }
    }
}

fn default_trigger() -> TriggerSpec {
    TriggerSpec::Tt
}

/// When the trigger is evaluated.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Evaluation {
    /// At every controller sample (periodic event-triggered control).
    #[default]
    Periodic,
    /// At every plant step.
    Continuous,
}

/// The event-triggering rule.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TriggerSpec {
    /// Transmit every sample.
    Tt,
    /// The proposed Lyapunov rule.
    Lyapunov(etcoop_sim::triggers::lyapunov::LyapunovParams),
    /// Dynamic (Girard) version of the Lyapunov rule.
    Dynamic(etcoop_sim::triggers::dynamic::DynamicParams),
    /// `|e_m,j| ≥ m`.
    Fixed {
        /// Threshold, N·m.
        m: f64,
    },
    /// `|e_m,j| ≥ δ|τ̄_j| + m1`.
    Relative {
        /// δ ∈ (0, 1).
        delta: f64,
        /// m1 > 0, N·m.
        m1: f64,
    },
    /// Xing's switching threshold.
    Switching {
        /// δ ∈ (0, 1).
        delta: f64,
        /// m1 > 0, N·m.
        m1: f64,
        /// m2 > 0, N·m.
        m2: f64,
        /// Switching level D, N·m.
        level: f64,
    },
    /// ET-SMC state-error rule, `σ_i = ρ β / L`.
    StateError {
        /// ρ ∈ (0, 1).
        rho: f64,
        /// β (the switching gain of the SMC law).
        beta: f64,
        /// L, Lipschitz constant.
        lipschitz: f64,
    },
}

fn default_gravity() -> f64 {
    9.8
}
fn default_sample() -> f64 {
    0.01
}
/// The plant steps of the simulator's default step policy ([`etcoop_sim::RunConfig::default_plant_step`]).
pub use etcoop_sim::config::{PLANT_STEP_REFERENCE, PLANT_STEP_SMOOTH};

impl ScenarioSpec {
    /// The plant step of the run: `plant_step` when the file gives it, else the simulator's
    /// default step policy ([`etcoop_sim::RunConfig::default_plant_step`]) applied to this
    /// scenario's law, trigger, evaluation and plant. The smooth laws are none, gravity
    /// compensation and the backstepping laws (proposed, AB, AUAB); ET-SMC and ET-AC switch.
    pub fn plant_step(&self) -> f64 {
        if let Some(h) = self.plant_step {
            return h;
        }
        let smooth_law = matches!(
            self.controller,
            ControllerSpec::None
                | ControllerSpec::GravityCompensation { .. }
                | ControllerSpec::Ab(_)
                | ControllerSpec::Auab(_)
                | ControllerSpec::Proposed(_)
        );
        let run = etcoop_sim::StepInputs {
            smooth_law,
            time_triggered: matches!(self.trigger, TriggerSpec::Tt),
            per_sample: self.trigger_evaluation == Evaluation::Periodic,
            spatial: is_spatial(self),
        };
        etcoop_sim::RunConfig::default_plant_step(self.sample_time, run)
    }
}
fn default_seed() -> u64 {
    1
}

/// `seed`: a non-negative or negative 64-bit integer, as `u64` (a negative value is its two's
/// complement).
fn seed<'de, D: serde::Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
    struct V;
    impl serde::de::Visitor<'_> for V {
        type Value = u64;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("a 64-bit integer")
        }
        fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<u64, E> {
            Ok(v as u64)
        }
        fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<u64, E> {
            Ok(v)
        }
    }
    d.deserialize_u64(V)
}
fn default_disturbance() -> Disturbance {
    Disturbance::None
}

/// Plant numerics and divergence limits.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PlantSpec {
    /// Baumgarte position gain, 1/s².
    pub baumgarte_kp: f64,
    /// Baumgarte velocity gain, 1/s.
    pub baumgarte_kd: f64,
    /// Grasp position error that counts as constraint blow-up, m.
    pub max_constraint_error: f64,
    /// Object excursion from its start that counts as divergence, m.
    pub max_object_excursion: f64,
    /// Joint speed that counts as divergence, rad/s.
    pub max_joint_speed: f64,
    /// Smallest admissible singular value of an arm Jacobian.
    pub min_sigma: f64,
    /// Which engine integrates the plant: `exact` (the closed-chain model of theory §4,
    /// integrated with RK4; the default) or `rapier` (rapier3d, spatial scenarios only,
    /// docs/theory.md §12).
    pub engine: Engine,
    /// Options of the rapier engine (`[plant.rapier]`; only with `engine = "rapier"`).
    pub rapier: Option<RapierSpec>,
    /// How the exact engine is integrated: `rk4` (fixed steps of `plant_step`, the reference)
    /// or `dopri5` (adaptive Dormand–Prince 5(4), steps of at most `plant_step`).
    pub integrator: IntegratorKind,
    /// Error tolerance per step of `dopri5` (per state component `tol (1 + |y_i|)`).
    pub tolerance: f64,
}

/// `[plant.rapier]`: the rapier engine's step, solver iterations and weld kind.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RapierSpec {
    /// Step, s (0 < dt ≤ 1 ms).
    pub dt: f64,
    /// Solver iterations (substeps) per step, 1–1000.
    pub solver_iterations: usize,
    /// PGS iterations per substep, 1–1000.
    pub pgs_iterations: usize,
    /// How the object is welded to the tools.
    pub weld: RapierWeld,
}

impl Default for RapierSpec {
    /// The engine's defaults (`etcoop_rapier::RapierOptions::default()`; a test of the `rapier`
    /// feature checks that they agree).
    fn default() -> Self {
        RapierSpec {
            dt: 1e-3,
            solver_iterations: 40,
            pgs_iterations: 1,
            weld: RapierWeld::Multibody,
        }
    }
}

/// `plant.rapier.weld`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum RapierWeld {
    /// The object is a link of arm 1's multibody; the other arms close the loop with impulse
    /// fixed joints.
    #[default]
    Multibody,
    /// Every arm welded to the free object by an impulse fixed joint.
    Impulse,
}

/// `plant.integrator`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorKind {
    /// Classical RK4, fixed steps.
    #[default]
    Rk4,
    /// Adaptive Dormand–Prince 5(4).
    Dopri5,
}

impl PlantSpec {
    /// The integration method of this plant section.
    pub fn method(&self) -> etcoop_sim::integrator::Method {
        match self.integrator {
            IntegratorKind::Rk4 => etcoop_sim::integrator::Method::Rk4,
            IntegratorKind::Dopri5 => etcoop_sim::integrator::Method::Dopri5 {
                tolerance: self.tolerance,
            },
        }
    }
}

/// The engine that integrates the plant.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Engine {
    /// The closed-chain model (KKT with Baumgarte stabilisation) integrated with RK4.
    #[default]
    Exact,
    /// rapier3d: multibody arms, welded object, soft-TGS solver (spatial scenarios only).
    Rapier,
}

impl Default for PlantSpec {
    fn default() -> Self {
        let l = etcoop_sim::plant::DivergenceLimits::default();
        PlantSpec {
            baumgarte_kp: 2500.0,
            baumgarte_kd: 100.0,
            max_constraint_error: l.max_constraint_error,
            max_object_excursion: l.max_object_excursion,
            max_joint_speed: l.max_joint_speed,
            min_sigma: l.min_sigma,
            engine: Engine::Exact,
            rapier: None,
            integrator: IntegratorKind::Rk4,
            tolerance: 1e-10,
        }
    }
}

/// The object. Planar scenarios use `inertia`, `length`, `height`, `initial_pose` and
/// `initial_velocity`; spatial ones (arms with `preset = "scorbot-er-vplus"` or `urdf`) use
/// `inertia_diagonal` (and `inertia_products`), `size`, `initial_position`, `initial_rpy` and
/// `initial_twist`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// kg.
    pub mass: f64,
    /// Planar: kg·m² about the centre of mass (normal to the plane).
    #[serde(default)]
    pub inertia: Option<f64>,
    /// m (drawing, URDF).
    #[serde(default)]
    pub length: f64,
    /// m (drawing).
    #[serde(default)]
    pub height: f64,
    /// Planar: `(p_x, p_z, φ)` at t = 0.
    #[serde(default)]
    pub initial_pose: Option<[f64; 3]>,
    /// Planar: twist at t = 0.
    #[serde(default)]
    pub initial_velocity: [f64; 3],
    /// Spatial: `(I_xx, I_yy, I_zz)` about the centre of mass in the object frame, kg·m².
    #[serde(default)]
    pub inertia_diagonal: Option<[f64; 3]>,
    /// Spatial: `(I_xy, I_xz, I_yz)`, kg·m² (default 0).
    #[serde(default)]
    pub inertia_products: Option<[f64; 3]>,
    /// Spatial: box size along the object's x, y, z, m (drawing, URDF).
    #[serde(default)]
    pub size: Option<[f64; 3]>,
    /// Spatial: centre of mass at t = 0, world, m.
    #[serde(default)]
    pub initial_position: Option<[f64; 3]>,
    /// Spatial: orientation at t = 0, URDF roll–pitch–yaw (`R_z(y) R_y(p) R_x(r)`), rad.
    #[serde(default)]
    pub initial_rpy: Option<[f64; 3]>,
    /// Spatial: twist `(v_x, v_y, v_z, ω_x, ω_y, ω_z)` at t = 0, world axes (default 0; must be
    /// one the chain can follow).
    #[serde(default)]
    pub initial_twist: Option<[f64; 6]>,
}

/// One arm.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    /// Name.
    #[serde(default)]
    pub name: String,
    /// Parameter preset: `scorbot-planar-3r` (planar; supplies `links` and `tool_offset` when
    /// they are absent) or `scorbot-er-vplus` (a spatial 5-DOF arm).
    #[serde(default)]
    pub preset: Option<String>,
    /// Spatial: a URDF file (relative paths from the scenario file's directory) with
    /// revolute/continuous/fixed joints; `tool_frame` names the end-effector link.
    #[serde(default)]
    pub urdf: Option<String>,
    /// Spatial: the URDF link that is the tool frame (default `tool`).
    #[serde(default)]
    pub tool_frame: Option<String>,
    /// Planar: base position `(x, z)`, m.
    #[serde(default)]
    pub base: Option<[f64; 2]>,
    /// Planar: base angle, rad.
    #[serde(default)]
    pub base_angle: f64,
    /// Planar: IK branch.
    #[serde(default)]
    pub elbow: Option<Elbow>,
    /// Spatial: base frame origin in the world, m.
    #[serde(default)]
    pub base_position: Option<[f64; 3]>,
    /// Spatial: base frame orientation, URDF roll–pitch–yaw, rad (default 0).
    #[serde(default)]
    pub base_rpy: Option<[f64; 3]>,
    /// Spatial: joint angles where inverse kinematics of the start pose begins, rad (default:
    /// the preset's, or zeros).
    #[serde(default)]
    pub q_guess: Option<Vec<f64>>,
    /// Spatial: effort limits per joint, N·m, replacing the model's (default: the preset's /
    /// the URDF's).
    #[serde(default)]
    pub effort_limits: Option<Vec<f64>>,
    /// Spatial: viscous joint friction `b` per joint, N·m·s/rad, replacing the model's (default:
    /// the preset's, 0, or the URDF's `<dynamics damping>`); a planar arm gives it per link.
    #[serde(default)]
    pub friction: Option<Vec<f64>>,
    /// Spatial: Coulomb friction level `f_c` per joint, N·m (smoothed: `f_c tanh(q̇/ω_c)`),
    /// replacing the model's (default: the preset's, 0, or the URDF's `<dynamics friction>`).
    #[serde(default)]
    pub coulomb: Option<Vec<f64>>,
    /// Spatial: velocity scale `ω_c` of the smoothed Coulomb friction per joint, rad/s
    /// (default: the model's, 0.05).
    #[serde(default)]
    pub coulomb_velocity: Option<Vec<f64>>,
    /// Tool point in the last link frame, m (default: the last link's tip).
    #[serde(default)]
    pub tool_offset: Option<[f64; 2]>,
    /// Tool angle relative to the last link, rad.
    #[serde(default)]
    pub tool_angle: f64,
    /// The grasp on the object.
    pub grasp: GraspSpec,
    /// Planar: links from the base out.
    #[serde(default)]
    pub links: Vec<LinkSpec>,
}

/// A grasp: planar `point` and `angle`, or spatial `position` and `rpy` (the tool frame in the
/// object frame, `G_i`).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GraspSpec {
    /// Planar: grasp point in the object frame, m.
    #[serde(default)]
    pub point: Option<[f64; 2]>,
    /// Planar: tool angle relative to the object, rad.
    #[serde(default)]
    pub angle: f64,
    /// Spatial: tool-frame origin in the object frame, m.
    #[serde(default)]
    pub position: Option<[f64; 3]>,
    /// Spatial: tool-frame orientation in the object frame, URDF roll–pitch–yaw, rad.
    #[serde(default)]
    pub rpy: Option<[f64; 3]>,
}

/// A link.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    /// m.
    pub length: f64,
    /// kg.
    pub mass: f64,
    /// Centre of mass in the link frame, m (default mid-link).
    #[serde(default)]
    pub com: Option<[f64; 2]>,
    /// Inertia about the centre of mass, kg·m² (default uniform rod `m l²/12`).
    #[serde(default)]
    pub inertia: Option<f64>,
    /// Gear ratio.
    #[serde(default = "one")]
    pub gear_ratio: f64,
    /// Rotor inertia, kg·m².
    #[serde(default)]
    pub rotor_inertia: f64,
    /// Viscous friction b, N·m·s/rad.
    #[serde(default)]
    pub friction: f64,
    /// Coulomb friction level f_c, N·m (smoothed: `f_c tanh(q̇/ω_c)`).
    #[serde(default)]
    pub coulomb: f64,
    /// Velocity scale ω_c of the smoothed Coulomb friction, rad/s.
    #[serde(default = "default_coulomb_velocity")]
    pub coulomb_velocity: f64,
    /// Joint angle offset, rad.
    #[serde(default)]
    pub offset: f64,
}

fn one() -> f64 {
    1.0
}
fn default_coulomb_velocity() -> f64 {
    etcoop_model::arm::DEFAULT_COULOMB_VELOCITY
}

/// The controller section.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ControllerSpec {
    /// Zero torque.
    None,
    /// `τ = G_r + JᵀW†G_o` from the controller's belief.
    GravityCompensation {
        /// Belief error: the controller's masses and inertias are the plant's times `1 + model_error`.
        #[serde(default)]
        model_error: f64,
    },
    /// Traditional adaptive backstepping (k1 = c2, k2 = c3).
    Ab(etcoop_sim::controllers::adaptive_backstepping::BacksteppingParams),
    /// State-augmented adaptive backstepping.
    Auab(etcoop_sim::controllers::adaptive_backstepping::BacksteppingParams),
    /// The proposed law: AUAB + nonlinear damping.
    Proposed(etcoop_sim::controllers::adaptive_backstepping::BacksteppingParams),
    /// ET-SMC (Kumari et al.): joint-space sliding mode, unsmoothed sign.
    EtSmc(etcoop_sim::controllers::et_smc::EtSmcParams),
    /// ET-AC (Xing et al.): object-space Slotine–Li adaptive control.
    EtAc(etcoop_sim::controllers::et_ac::EtAcParams),
    /// A law of a spatial scenario: the same kinds with the spatial parameters ([`from_value`]
    /// reads a spatial scenario's `[controller]` of kind `ab`, `auab`, `proposed`, `et-smc` or
    /// `et-ac` into it; `none` and `gravity-compensation` are the variants above on both
    /// systems).
    #[serde(skip)]
    Spatial(SpatialControllerSpec),
}

/// The laws of a spatial scenario's controller section (kinds as [`ControllerSpec`]'s).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum SpatialControllerSpec {
    /// Traditional adaptive backstepping on the 3-D chain (theory §12).
    Ab(Spatial3d),
    /// State-augmented adaptive backstepping on the 3-D chain.
    Auab(Spatial3d),
    /// The proposed law on the 3-D chain.
    Proposed(Spatial3d),
    /// ET-SMC on the spatial arms.
    EtSmc(etcoop_sim::controllers::et_smc::SpatialEtSmcParams),
    /// ET-AC on the spatial task.
    EtAc(etcoop_sim::controllers::et_ac::SpatialEtAcParams),
}

impl SpatialControllerSpec {
    /// The law's own belief error `model_error`.
    pub fn model_error(&self) -> f64 {
        match self {
            SpatialControllerSpec::Ab(p)
            | SpatialControllerSpec::Auab(p)
            | SpatialControllerSpec::Proposed(p) => p.model_error,
            SpatialControllerSpec::EtSmc(p) => p.model_error,
            SpatialControllerSpec::EtAc(p) => p.model_error,
        }
    }

    /// The force loop's parameters.
    pub fn force(&self) -> &etcoop_sim::controllers::object_space::ForceLoopParams {
        match self {
            SpatialControllerSpec::Ab(p)
            | SpatialControllerSpec::Auab(p)
            | SpatialControllerSpec::Proposed(p) => &p.force,
            SpatialControllerSpec::EtSmc(p) => &p.force,
            SpatialControllerSpec::EtAc(p) => &p.force,
        }
    }
}

/// The controller kinds that were spelled with a `-3d` suffix, and the kind that replaces each.
pub const RENAMED_CONTROLLER_KINDS: &[(&str, &str)] = &[
    ("proposed-3d", "proposed"),
    ("auab-3d", "auab"),
    ("ab-3d", "ab"),
];

/// Whether the scenario tree has a spatial arm (`urdf` or a spatial preset).
fn tree_is_spatial(v: &toml::Value) -> bool {
    v.get("arms")
        .and_then(|a| a.as_array())
        .is_some_and(|arms| {
            arms.iter().any(|a| {
                a.get("urdf").is_some()
                    || a.get("preset")
                        .and_then(|p| p.as_str())
                        .is_some_and(|p| SPATIAL_PRESETS.contains(&p))
            })
        })
}

/// The controller section's kind, if it is a string.
fn controller_kind(v: &toml::Value) -> Option<&str> {
    v.get("controller")?.get("kind")?.as_str()
}

/// Expand presets in the value tree (so `--set` can address preset links), then deserialise with
/// field paths in errors (two phases, [`crate::decode`]). Returns `(path, message)` on failure.
pub fn from_value(mut v: toml::Value) -> Result<ScenarioSpec, (String, String)> {
    expand_presets(&mut v)?;
    removed_fields(&v)?;
    no_planar_links(&v)?;
    if let Some(k) = controller_kind(&v) {
        if let Some((_, new)) = RENAMED_CONTROLLER_KINDS.iter().find(|(old, _)| *old == k) {
            return Err((
                "controller.kind".into(),
                format!(
                    "`{k}` is now `{new}`: the laws have one kind on planar and spatial \
                     scenarios, with the same parameter names (docs/scenarios.md)"
                ),
            ));
        }
    }
    decode::numbers(&v, "")?;
    // The controller section is read last: its parameters depend on whether the arms are
    // spatial, known once the rest of the scenario has decoded (so an error elsewhere is
    // reported at its own field, not as a controller one).
    let controller = v.as_table_mut().and_then(|t| {
        let c = t.remove("controller")?;
        let mut none = toml::Table::new();
        none.insert("kind".into(), "none".into());
        t.insert("controller".into(), toml::Value::Table(none));
        Some(c)
    });
    for (key, kinds) in TAGGED {
        if *key == "controller" {
            continue;
        }
        if let Some(t) = v.get(key) {
            decode::tagged(t, key, kinds)?;
        }
    }
    if let Some(k) = v.get("kernels") {
        crate::kernels::check_tagged(k)?;
    }
    let mut spec: ScenarioSpec = decode::at(v, "").map_err(|(p, m)| {
        let p = if p.is_empty() {
            "(top level)".into()
        } else {
            p
        };
        (p, m)
    })?;
    if let Some(c) = controller {
        let spatial = is_spatial(&spec);
        let kinds = if spatial {
            SPATIAL_CONTROLLER_KINDS
        } else {
            CONTROLLER_KINDS
        };
        decode::tagged(&c, "controller", kinds)?;
        let law = !matches!(
            c.get("kind").and_then(|k| k.as_str()),
            Some("none" | "gravity-compensation")
        );
        spec.controller = if spatial && law {
            ControllerSpec::Spatial(decode::at(c, "controller")?)
        } else {
            decode::at(c, "controller")?
        };
    }
    Ok(spec)
}

/// The tagged sections of a scenario and their kinds (phase 1 of [`from_value`]).
pub const TAGGED: &[(&str, Kinds)] = &[
    ("controller", CONTROLLER_KINDS),
    ("trigger", TRIGGER_KINDS),
    ("disturbance", DISTURBANCE_KINDS),
    ("reference", REFERENCE_KINDS),
    ("network", crate::network::KINDS),
];

/// [`kinds_at`] for the scenario tree `root`: a spatial scenario's `[controller]` has the
/// spatial parameters of its laws ([`SPATIAL_CONTROLLER_KINDS`]).
pub fn kinds_in(root: &toml::Value, parts: &[&str]) -> Option<(String, Kinds)> {
    match parts {
        ["controller"] if tree_is_spatial(root) => {
            Some(("controller".into(), SPATIAL_CONTROLLER_KINDS))
        }
        _ => kinds_at(parts),
    }
}

/// The kinds of the tagged table at the override path `parts` (`["trigger"]`,
/// `["network", "jitter"]`, `["kernels", "sensor", "load", "0", "exec"]`, …) and its path in
/// the spec's notation (`kernels.sensor.load[0].exec`); `None` when the table is not tagged.
pub fn kinds_at(parts: &[&str]) -> Option<(String, Kinds)> {
    const NODES: [&str; 3] = ["sensor", "controller", "actuator"];
    match parts {
        [key] => TAGGED
            .iter()
            .find(|(k, _)| k == key)
            .map(|(k, kinds)| (k.to_string(), *kinds)),
        ["network", "jitter"] => Some(("network.jitter".into(), JITTER_KINDS)),
        ["kernels", node, "exec"] if NODES.contains(node) => {
            Some((format!("kernels.{node}.exec"), crate::kernels::EXEC_KINDS))
        }
        ["kernels", node, "load", i, "exec"]
            if NODES.contains(node) && i.parse::<usize>().is_ok() =>
        {
            Some((
                format!("kernels.{node}.load[{i}].exec"),
                crate::kernels::EXEC_KINDS,
            ))
        }
        _ => None,
    }
}

/// `[controller]` kinds (one line per [`ControllerSpec`] variant).
pub const CONTROLLER_KINDS: Kinds = &[
    ("none", decode::no_params),
    (
        "gravity-compensation",
        params::<shadow::GravityCompensation>,
    ),
    ("ab", params::<BacksteppingParams>),
    ("auab", params::<BacksteppingParams>),
    ("proposed", params::<BacksteppingParams>),
    (
        "et-smc",
        params::<etcoop_sim::controllers::et_smc::EtSmcParams>,
    ),
    (
        "et-ac",
        params::<etcoop_sim::controllers::et_ac::EtAcParams>,
    ),
];

/// `[controller]` kinds of a spatial scenario: the same names, the laws with their spatial
/// parameters ([`SpatialControllerSpec`]).
pub const SPATIAL_CONTROLLER_KINDS: Kinds = &[
    ("none", decode::no_params),
    (
        "gravity-compensation",
        params::<shadow::GravityCompensation>,
    ),
    ("ab", params::<Spatial3d>),
    ("auab", params::<Spatial3d>),
    ("proposed", params::<Spatial3d>),
    (
        "et-smc",
        params::<etcoop_sim::controllers::et_smc::SpatialEtSmcParams>,
    ),
    (
        "et-ac",
        params::<etcoop_sim::controllers::et_ac::SpatialEtAcParams>,
    ),
];

type Spatial3d = etcoop_sim::controllers::spatial_backstepping::SpatialBacksteppingParams;

/// `[trigger]` kinds (one line per [`TriggerSpec`] variant).
pub const TRIGGER_KINDS: Kinds = &[
    ("tt", decode::no_params),
    (
        "lyapunov",
        params::<etcoop_sim::triggers::lyapunov::LyapunovParams>,
    ),
    ("dynamic", check_dynamic),
    ("fixed", params::<shadow::Fixed>),
    ("relative", params::<shadow::Relative>),
    ("switching", params::<shadow::Switching>),
    ("state-error", params::<shadow::StateError>),
];

/// `dynamic` flattens the Lyapunov parameters (serde's `flatten` loses the path): its own
/// fields and the Lyapunov ones are checked apart.
fn check_dynamic(v: toml::Value, path: &str) -> Result<(), decode::FieldError> {
    let mut base = v.as_table().cloned().unwrap_or_default();
    let mut own = toml::Table::new();
    for k in ["lambda", "theta", "nu0"] {
        if let Some(x) = base.remove(k) {
            own.insert(k.into(), x);
        }
    }
    params::<shadow::DynamicOwn>(toml::Value::Table(own), path)?;
    params::<etcoop_sim::triggers::lyapunov::LyapunovParams>(toml::Value::Table(base), path)?;
    params::<etcoop_sim::triggers::dynamic::DynamicParams>(v, path)
}

/// `[disturbance]` kinds ([`Disturbance`]).
pub const DISTURBANCE_KINDS: Kinds = &[
    ("none", decode::no_params),
    ("paper", params::<shadow::PaperDisturbance>),
];

/// `[reference]` kinds ([`Trajectory`]).
pub const REFERENCE_KINDS: Kinds = &[
    ("hold", params::<shadow::Hold>),
    ("lemniscate", params::<shadow::Lemniscate>),
];

/// Field-for-field images of the struct variants, used only to check their fields with paths
/// (the values are then taken from the real enum). `tests/decode.rs` checks that each accepts
/// exactly what its variant accepts.
#[allow(dead_code)]
mod shadow {
    use serde::Deserialize;

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct GravityCompensation {
        #[serde(default)]
        model_error: f64,
    }
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct DynamicOwn {
        #[serde(default)]
        lambda: f64,
        #[serde(default)]
        theta: f64,
        #[serde(default)]
        nu0: f64,
    }
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Fixed {
        m: f64,
    }
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Relative {
        delta: f64,
        m1: f64,
    }
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Switching {
        delta: f64,
        m1: f64,
        m2: f64,
        level: f64,
    }
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct StateError {
        rho: f64,
        beta: f64,
        lipschitz: f64,
    }
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct PaperDisturbance {
        #[serde(default)]
        scale: f64,
        #[serde(default)]
        joints: [usize; 3],
    }
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Hold {
        pose: [f64; 3],
    }
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Lemniscate {
        center: [f64; 2],
        amplitude: f64,
        #[serde(default)]
        rate: f64,
        #[serde(default)]
        phi: f64,
    }
}

fn expand_presets(v: &mut toml::Value) -> Result<(), (String, String)> {
    let Some(arms) = v.get_mut("arms").and_then(|a| a.as_array_mut()) else {
        return Ok(());
    };
    for (i, arm) in arms.iter_mut().enumerate() {
        let Some(t) = arm.as_table_mut() else {
            continue;
        };
        let Some(p) = t.get("preset").cloned() else {
            continue;
        };
        let name = p.as_str().unwrap_or("");
        match name {
            // Spatial presets are expanded in compile (`crate::spatial`).
            "scorbot-er-vplus" => {}
            "scorbot-planar-3r" => {
                if !t.contains_key("links") {
                    let links: Vec<toml::Value> = etcoop_model::presets::scorbot_planar_links()
                        .iter()
                        .map(|l| {
                            let mut m = toml::Table::new();
                            m.insert("length".into(), l.length.into());
                            m.insert("mass".into(), l.mass.into());
                            m.insert("gear_ratio".into(), l.gear_ratio.into());
                            m.insert("rotor_inertia".into(), l.rotor_inertia.into());
                            toml::Value::Table(m)
                        })
                        .collect();
                    t.insert("links".into(), toml::Value::Array(links));
                }
                if !t.contains_key("tool_offset") {
                    t.insert(
                        "tool_offset".into(),
                        toml::Value::Array(vec![0.145.into(), 0.0.into()]),
                    );
                }
            }
            other => {
                return Err((
                    format!("arms[{i}].preset"),
                    format!(
                        "unknown preset `{other}` (known: scorbot-planar-3r, scorbot-er-vplus)"
                    ),
                ))
            }
        }
    }
    Ok(())
}

/// The preset names of spatial arms.
pub const SPATIAL_PRESETS: &[&str] = &["scorbot-er-vplus"];

fn arm_is_spatial(a: &ArmSpec) -> bool {
    a.urdf.is_some()
        || a.preset
            .as_deref()
            .is_some_and(|p| SPATIAL_PRESETS.contains(&p))
}

/// Whether the scenario is spatial (some arm is).
pub fn is_spatial(spec: &ScenarioSpec) -> bool {
    spec.arms.iter().any(arm_is_spatial)
}

/// Fields that were removed from spatial scenarios, with what replaces them:
/// `controller.payload_belief` (the 3-D laws take their model from `[belief]`).
pub fn removed_fields(v: &toml::Value) -> Result<(), (String, String)> {
    if v.get("controller")
        .and_then(|c| c.get("payload_belief"))
        .is_some()
    {
        return Err((
            "controller.payload_belief".into(),
            "was removed: the 3-D laws take their model from `[belief]` like every controller; \
             use belief.object_mass and belief.object_inertia (0 = payload unknown, 1 = known; \
             docs/scenarios.md)"
                .into(),
        ));
    }
    Ok(())
}

/// A spatial arm (`urdf` or a spatial preset) takes its links from its model: a `links` key,
/// even an empty list, is a planar-arm field. Checked on the tree, where an empty list and an
/// absent key differ.
pub fn no_planar_links(v: &toml::Value) -> Result<(), (String, String)> {
    let Some(arms) = v.get("arms").and_then(|a| a.as_array()) else {
        return Ok(());
    };
    for (i, a) in arms.iter().enumerate() {
        let spatial = a.get("urdf").is_some()
            || a.get("preset")
                .and_then(|p| p.as_str())
                .is_some_and(|p| SPATIAL_PRESETS.contains(&p));
        if spatial && a.get("links").is_some() {
            return Err((
                format!("arms[{i}].links"),
                "is a planar-arm field; remove it (a spatial arm's links come from its preset or URDF, see docs/scenarios.md)".into(),
            ));
        }
    }
    Ok(())
}
