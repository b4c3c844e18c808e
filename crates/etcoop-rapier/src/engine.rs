//! The rapier world built from a [`SpatialSystem`], stepped with held joint torques.
//!
//! ## How the world is built (docs/theory.md, "rapier3d engine")
//! - **Arms**: one fixed rigid body per arm at `X_W_base`, then one dynamic body per link, posed
//!   at its body frame `B_j` (so rapier's body pose is the model's `X_W_Bj`), with the model's
//!   mass, centre of mass and full inertia tensor (`MassProperties::with_inertia_matrix`), no
//!   collider (the paper's chain has no contacts). Each joint is a **reduced-coordinate
//!   multibody** revolute joint (`MultibodyJointSet`): rapier frees the local x axis of the joint
//!   frame, so `local_frame1 = X_origin,j · R_a` (in the parent's frame) and
//!   `local_frame2 = R_a` (in the child's) with `R_a e_x = a_j`; then
//!   `X_parent_child = X_origin,j · Rot(a_j, θ_j)` and rapier's coordinate `θ_j` *is* the model's
//!   `q_j`. Rapier's coordinates start at zero, so the initial angles are applied as generalized
//!   displacements (`Multibody::apply_displacements`) before the first step.
//! - **Drive terms**: armature (`Multibody::armature_mut`) = reflected rotor inertia
//!   `Ge² I_m` (added to the mass-matrix diagonal, as in the model); viscous friction `b` =
//!   rapier's per-DoF joint damping (`damping_mut`, integrated implicitly; rapier's default 0.1 is
//!   overwritten); Coulomb friction `f_c` = rapier's dry joint friction (`frictions_mut`,
//!   MuJoCo's `frictionloss`: a hard velocity constraint bounded by `f_c`, where the model uses the
//!   smooth `f_c tanh(q̇/ω_c)`); the effort limit saturates the commanded torque, `τ ←
//!   clamp(τ, ±τ_max)`, before the disturbance is subtracted, as in the exact plant.
//! - **Joint torques**: `τ_j` enters as a pair of body torques `+τ_j â_j` on link `j` and
//!   `−τ_j â_j` on its parent (`â_j` the world joint axis): the generalized force of that pair is
//!   exactly `τ_j` on joint `j` and zero elsewhere.
//! - **Object and grasps**: the object is a dynamic body at its centre of mass with the model's
//!   mass and inertia. A multibody cannot contain a loop (`MultibodyJointSet::insert` refuses a
//!   joint that closes one), so [`Weld::Multibody`] makes the object a link of arm 1's multibody
//!   through a fixed multibody joint (an exact weld in reduced coordinates) and closes the loop
//!   with an impulse `FixedJoint` between arm 2's tool and the object; [`Weld::Impulse`] welds
//!   the object to every tool with an impulse `FixedJoint`. Impulse joints are solved by rapier's
//!   soft, substepped PGS solver, so those welds are only approximately rigid: the weld error is
//!   the engine's figure of merit ([`RapierPlant::weld_errors`]).
//! - **Time stepping**: `dt` per step, `solver_iterations` substeps of `dt/solver_iterations`
//!   (rapier's soft-TGS solver; the multibody mass matrix and free accelerations are recomputed at
//!   every substep), gravity `(0, 0, −g)`, no sleeping, no collision detection.
use crate::convert::{pose_from_r, pose_to_r, vec_to_r};
use crate::error::RapierError;
use etcoop_model::spatial::algorithms::forward_kinematics::forward_kinematics;
use etcoop_model::spatial::se3::{so3_log, Pose, Vec3};
use etcoop_model::spatial::SpatialSystem;
use rapier3d_f64::glamx::{DMat3, DQuat, DVec3};
use rapier3d_f64::math::Pose as RPose;
use rapier3d_f64::prelude::{
    GenericJointBuilder, ImpulseJointHandle, JointAxesMask, MassProperties, MultibodyIndex,
    PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
};

/// Largest admissible step, s (dt ≤ 1 ms). Accuracy follows the substep
/// `dt / solver_iterations` (docs/benchmarks.md, "rapier engine"); the bound keeps the engine's
/// step no coarser than the exact plant's 1 ms RK4 reference and the 10 ms control period a
/// whole number of steps.
pub const MAX_DT: f64 = 1e-3;

/// How the object is attached to the tools.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Weld {
    /// The object is a link of arm 1's multibody (fixed multibody joint: exact); arm 2 (and any
    /// further arm) closes the loop with an impulse `FixedJoint`.
    Multibody,
    /// The object is a free body, welded to every tool by an impulse `FixedJoint`; every
    /// interaction wrench comes from a joint impulse.
    Impulse,
}

impl Weld {
    /// The option's name in scenario files.
    pub fn name(&self) -> &'static str {
        match self {
            Weld::Multibody => "multibody",
            Weld::Impulse => "impulse",
        }
    }

    /// Parse the scenario name.
    pub fn from_name(s: &str) -> Option<Weld> {
        match s {
            "multibody" => Some(Weld::Multibody),
            "impulse" => Some(Weld::Impulse),
            _ => None,
        }
    }
}

/// Engine options (scenario `[plant.rapier]`).
#[derive(Clone, Debug, PartialEq)]
pub struct RapierOptions {
    /// Step `dt`, s (`0 < dt ≤` [`MAX_DT`]).
    pub dt: f64,
    /// Solver iterations per step (rapier's substeps), ≥ 1.
    pub solver_iterations: usize,
    /// Internal PGS iterations per substep, ≥ 1.
    pub pgs_iterations: usize,
    /// How the object is welded to the tools.
    pub weld: Weld,
}

impl Default for RapierOptions {
    /// `dt = 1 ms`, 40 solver iterations (25 µs substeps), 1 PGS iteration, [`Weld::Multibody`]:
    /// the object pose agrees with the exact plant to 0.8 mm over 1 s of the passive run with
    /// sub-µm welds (docs/benchmarks.md, "rapier engine").
    fn default() -> Self {
        RapierOptions {
            dt: 1e-3,
            solver_iterations: 40,
            pgs_iterations: 1,
            weld: Weld::Multibody,
        }
    }
}

impl RapierOptions {
    /// Check the ranges; `path` prefixes the field names (e.g. `plant.rapier`).
    pub fn validate(&self, path: &str) -> Result<(), RapierError> {
        self.validate_basic(path)?;
        if self.dt > MAX_DT {
            return Err(RapierError::InvalidOption {
                field: format!("{path}.dt"),
                reason: format!("must be at most {MAX_DT} s"),
                value: self.dt,
            });
        }
        Ok(())
    }

    /// Like [`validate`](Self::validate) without the `dt ≤ 1 ms` bound (for step-size studies).
    pub fn validate_basic(&self, path: &str) -> Result<(), RapierError> {
        if !self.dt.is_finite() || self.dt <= 0.0 {
            return Err(RapierError::InvalidOption {
                field: format!("{path}.dt"),
                reason: "must be positive and finite".into(),
                value: self.dt,
            });
        }
        for (name, v) in [
            ("solver_iterations", self.solver_iterations),
            ("pgs_iterations", self.pgs_iterations),
        ] {
            if v == 0 || v > 1000 {
                return Err(RapierError::InvalidOption {
                    field: format!("{path}.{name}"),
                    reason: "must be between 1 and 1000".into(),
                    value: v as f64,
                });
            }
        }
        Ok(())
    }
}

/// Where one joint lives in the rapier world.
#[derive(Clone, Copy, Debug)]
struct JointRef {
    /// The link body driven by the joint.
    child: RigidBodyHandle,
    /// Its parent link (`None`: the fixed base).
    parent: Option<RigidBodyHandle>,
    /// The multibody and the link's id in it.
    mb: MultibodyIndex,
    link: usize,
    /// Index of the joint's DoF in the multibody's generalized vectors.
    dof: usize,
    /// Joint axis in the child's frame.
    axis: DVec3,
    /// Effort limit (`f64::INFINITY`: none).
    effort: f64,
}

/// An impulse weld between a tool and the object.
#[derive(Clone, Copy, Debug)]
struct ImpulseWeld {
    arm: usize,
    handle: ImpulseJointHandle,
}

/// The rapier engine for a spatial system.
pub struct RapierPlant {
    world: PhysicsWorld,
    opts: RapierOptions,
    /// Per-arm joints (stacked in the model's order).
    joints: Vec<JointRef>,
    /// Per-arm: tool body and `X_B_tool`.
    tools: Vec<(RigidBodyHandle, RPose)>,
    /// Per-arm grasp `G_i`.
    grasps: Vec<Pose>,
    /// The object body (`None`: arms only).
    object: Option<RigidBodyHandle>,
    /// The object's multibody link (with [`Weld::Multibody`]).
    object_link: Option<(MultibodyIndex, usize)>,
    welds: Vec<ImpulseWeld>,
    n_arms: usize,
    t: f64,
    steps: u64,
    q: Vec<f64>,
    qd: Vec<f64>,
    tau_applied: Vec<f64>,
    wrench: Vec<f64>,
    /// Object mass, body-frame inertia and gravity (for the derived wrench of arm 1).
    object_mass: f64,
    object_inertia: etcoop_model::spatial::se3::Mat3,
    gravity: f64,
    /// Object twist at the start of the last step.
    prev_twist: [f64; 6],
    /// Length of the last step, s.
    last_h: f64,
    /// Disturbance buffer of [`advance_to`](Self::advance_to) (Σn).
    tau_d: Vec<f64>,
}

impl std::fmt::Debug for RapierPlant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RapierPlant")
            .field("opts", &self.opts)
            .field("t", &self.t)
            .field("q", &self.q)
            .finish_non_exhaustive()
    }
}

fn mass_props(mass: f64, com: &Vec3, inertia: &etcoop_model::spatial::se3::Mat3) -> MassProperties {
    MassProperties::with_inertia_matrix(vec_to_r(com), mass, crate::convert::mat_to_r(inertia))
}

impl RapierPlant {
    /// Build the world for `sys` (validated) at joint angles `q0` (stacked, Σn) at rest. The
    /// object pose follows from arm 1's tool (`X_W_O = X_W_tool,1 · G_1⁻¹`); every other tool
    /// must then sit on its grasp to 1e-9 m / rad.
    pub fn new(sys: &SpatialSystem, q0: &[f64], opts: &RapierOptions) -> Result<Self, RapierError> {
        Self::build(sys, q0, opts, true)
    }

    /// [`new`](Self::new) with initial joint rates `qd0` (Σn) and object twist `twist0`
    /// (`(v_o, ω_o)`, world axes), which must be admissible for the closed chain (the caller's
    /// initial state, e.g. `q̇_i = J_i⁺ W_iᵀ ν_o`). With [`Weld::Multibody`] the object's velocity
    /// follows from arm 1's rates.
    pub fn with_velocity(
        sys: &SpatialSystem,
        q0: &[f64],
        qd0: &[f64],
        twist0: &[f64; 6],
        opts: &RapierOptions,
    ) -> Result<Self, RapierError> {
        let mut p = Self::build(sys, q0, opts, true)?;
        if qd0.len() != p.q.len() {
            return Err(RapierError::Build(format!(
                "{} initial joint rates for {} joints",
                qd0.len(),
                p.q.len()
            )));
        }
        for (k, jr) in p.joints.iter().enumerate() {
            let mb = p
                .world
                .multibody_joints
                .get_multibody_mut(jr.mb)
                .ok_or_else(|| RapierError::Build("missing multibody".into()))?;
            mb.generalized_velocity_mut()[jr.dof] = qd0[k];
        }
        if let (Some(h), None) = (p.object, p.object_link) {
            let rb = &mut p.world.bodies[h];
            rb.set_linvel(DVec3::new(twist0[0], twist0[1], twist0[2]), true);
            rb.set_angvel(DVec3::new(twist0[3], twist0[4], twist0[5]), true);
        }
        p.refresh();
        Ok(p)
    }

    /// The arms alone (no object, no grasps) at `q0`, at rest: for unit checks of the drive terms.
    pub fn arms_only(
        sys: &SpatialSystem,
        q0: &[f64],
        opts: &RapierOptions,
    ) -> Result<Self, RapierError> {
        Self::build(sys, q0, opts, false)
    }

    fn build(
        sys: &SpatialSystem,
        q0: &[f64],
        opts: &RapierOptions,
        with_object: bool,
    ) -> Result<Self, RapierError> {
        opts.validate_basic("plant.rapier")?;
        let nj = sys.n_joints();
        if q0.len() != nj {
            return Err(RapierError::Build(format!(
                "{} initial joint angles for {} joints",
                q0.len(),
                nj
            )));
        }
        let mut world = PhysicsWorld::new();
        world.gravity = DVec3::new(0.0, 0.0, -sys.gravity);
        let ip = &mut world.integration_parameters;
        ip.dt = opts.dt;
        ip.num_solver_iterations = opts.solver_iterations;
        ip.num_internal_pgs_iterations = opts.pgs_iterations;
        // No contacts and no fast bodies: CCD off.
        ip.max_ccd_substeps = 0;

        // Per-arm kinematics at q0 (body poses and tool poses, model side).
        let mut tool_poses = Vec::with_capacity(sys.n_arms());
        let mut body_handles: Vec<Vec<RigidBodyHandle>> = Vec::with_capacity(sys.n_arms());
        let mut pending = Vec::with_capacity(nj);
        for (i, arm) in sys.arms.iter().enumerate() {
            let o = sys.offset(i);
            let mut d = arm.data();
            forward_kinematics(arm, &mut d, &q0[o..o + arm.dof()]);
            tool_poses.push(d.tool_pose);
            let base = world.insert_body(RigidBodyBuilder::fixed().pose(pose_to_r(&arm.base)));
            let mut handles = Vec::with_capacity(arm.dof());
            for (j, b) in arm.bodies.iter().enumerate() {
                let h = world.insert_body(
                    RigidBodyBuilder::dynamic()
                        .pose(pose_to_r(&d.body_pose[j]))
                        .additional_mass_properties(mass_props(b.mass, &b.com, &b.inertia))
                        .can_sleep(false),
                );
                let parent = b.parent.map(|p| handles[p]);
                let frame = DQuat::from_rotation_arc(DVec3::X, vec_to_r(&b.axis));
                let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                    .local_frame1(pose_to_r(&b.origin) * RPose::from_rotation(frame))
                    .local_frame2(RPose::from_rotation(frame))
                    .contacts_enabled(false)
                    .build();
                world
                    .insert_multibody_joint(parent.unwrap_or(base), h, joint)
                    .ok_or_else(|| {
                        RapierError::Build(format!(
                            "arms[{i}].bodies[{j}]: rapier refused the multibody joint"
                        ))
                    })?;
                handles.push(h);
                pending.push((h, parent, vec_to_r(&b.axis), b));
            }
            body_handles.push(handles);
        }

        let mut object = None;
        let mut welds = Vec::new();
        let grasps: Vec<Pose> = sys.grasps.iter().map(|g| g.offset).collect();
        if with_object {
            let x_o = tool_poses[0].compose(&grasps[0].inverse());
            for i in 1..sys.n_arms() {
                let want = x_o.compose(&grasps[i]);
                let (ep, er) = pose_error(&tool_poses[i], &want);
                if ep > 1e-9 || er > 1e-9 {
                    return Err(RapierError::Build(format!(
                        "arm {}: the initial joint angles put the tool {ep:.3e} m / {er:.3e} rad off its grasp of the object held by arm 1",
                        i + 1
                    )));
                }
            }
            let ob = &sys.object;
            let h = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(pose_to_r(&x_o))
                    .additional_mass_properties(mass_props(ob.mass, &Vec3::zeros(), &ob.inertia))
                    .can_sleep(false),
            );
            object = Some(h);
            for (i, arm) in sys.arms.iter().enumerate() {
                let tool_body = body_handles[i][arm.tool.body];
                let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_FIXED_AXES)
                    .local_frame1(pose_to_r(&arm.tool.placement))
                    .local_frame2(pose_to_r(&grasps[i]))
                    .contacts_enabled(false)
                    .build();
                if i == 0 && opts.weld == Weld::Multibody {
                    world
                        .insert_multibody_joint(tool_body, h, joint)
                        .ok_or_else(|| {
                            RapierError::Build("rapier refused the object's multibody weld".into())
                        })?;
                } else {
                    let handle = world.insert_impulse_joint(tool_body, h, joint);
                    welds.push(ImpulseWeld { arm: i, handle });
                }
            }
        }

        // Rapier roots every new multibody on a free joint until its forward kinematics sees that
        // the root body is fixed; settle that first, then the DoF indices are final.
        let mut roots: Vec<MultibodyIndex> = pending
            .iter()
            .filter_map(|(h, ..)| {
                world
                    .multibody_joints
                    .rigid_body_link(*h)
                    .map(|l| l.multibody)
            })
            .collect();
        roots.dedup();
        for &idx in &roots {
            let mb = world
                .multibody_joints
                .get_multibody_mut(idx)
                .ok_or_else(|| RapierError::Build("missing multibody".into()))?;
            mb.forward_kinematics(&world.bodies, true);
        }
        // Resolve multibody indices and DoFs now that the topology is final.
        let mut joints = Vec::with_capacity(nj);
        for (k, (h, parent, axis, b)) in pending.into_iter().enumerate() {
            let link = *world
                .multibody_joints
                .rigid_body_link(h)
                .ok_or_else(|| RapierError::Build(format!("joint {k} has no multibody link")))?;
            let mb = &world.multibody_joints[link.multibody];
            let dof = mb
                .link(link.id)
                .map(|l| l.assembly_id())
                .ok_or_else(|| RapierError::Build(format!("joint {k}: missing link")))?;
            joints.push(JointRef {
                child: h,
                parent,
                mb: link.multibody,
                link: link.id,
                dof,
                axis,
                effort: b.effort_limit.unwrap_or(f64::INFINITY),
            });
        }
        let object_link = match (object, opts.weld) {
            (Some(h), Weld::Multibody) => world
                .multibody_joints
                .rigid_body_link(h)
                .map(|l| (l.multibody, l.id)),
            _ => None,
        };

        // Drive terms and initial angles, per multibody.
        let mut k = 0;
        for arm in &sys.arms {
            for b in &arm.bodies {
                let jr = joints[k];
                let mb = world
                    .multibody_joints
                    .get_multibody_mut(jr.mb)
                    .ok_or_else(|| RapierError::Build("missing multibody".into()))?;
                mb.armature_mut()[jr.dof] = b.reflected_inertia();
                mb.damping_mut()[jr.dof] = b.friction;
                mb.frictions_mut()[jr.dof] = b.coulomb;
                let mut disp = vec![0.0; mb.ndofs()];
                disp[jr.dof] = q0[k];
                mb.apply_displacements(&disp);
                k += 1;
            }
        }
        // Forward kinematics from the coordinates, written to the bodies.
        for idx in roots {
            let mb = world
                .multibody_joints
                .get_multibody_mut(idx)
                .ok_or_else(|| RapierError::Build("missing multibody".into()))?;
            mb.forward_kinematics(&world.bodies, false);
            mb.update_rigid_bodies(&mut world.bodies, true);
        }

        let tools = sys
            .arms
            .iter()
            .enumerate()
            .map(|(i, a)| (body_handles[i][a.tool.body], pose_to_r(&a.tool.placement)))
            .collect();
        let mut plant = RapierPlant {
            world,
            opts: opts.clone(),
            joints,
            tools,
            grasps,
            object,
            object_link,
            welds,
            n_arms: sys.n_arms(),
            t: 0.0,
            steps: 0,
            q: vec![0.0; nj],
            qd: vec![0.0; nj],
            tau_applied: vec![0.0; nj],
            wrench: vec![0.0; 6 * sys.n_arms()],
            object_mass: sys.object.mass,
            object_inertia: sys.object.inertia,
            gravity: sys.gravity,
            prev_twist: [0.0; 6],
            last_h: opts.dt,
            tau_d: vec![0.0; nj],
        };
        plant.refresh();
        // The rapier coordinates must reproduce the model's configuration.
        for (k, (a, b)) in plant.q.iter().zip(q0).enumerate() {
            if (a - b).abs() > 1e-12 {
                return Err(RapierError::Build(format!(
                    "joint {k}: rapier coordinate {a} after setting {b}"
                )));
            }
        }
        Ok(plant)
    }

    /// The options the world was built with.
    pub fn options(&self) -> &RapierOptions {
        &self.opts
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Number of arms.
    pub fn n_arms(&self) -> usize {
        self.n_arms
    }

    /// Joint angles `q` (Σn), rad.
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Joint rates `q̇` (Σn), rad/s.
    pub fn qd(&self) -> &[f64] {
        &self.qd
    }

    /// The torque applied during the last step (`clamp(τ, ±τ_max) − τ_d`, Σn), N·m.
    pub fn applied_torque(&self) -> &[f64] {
        &self.tau_applied
    }

    /// Object pose `X_W_O` (centre of mass and orientation). Identity without an object.
    pub fn object_pose(&self) -> Pose {
        match self.object {
            Some(h) => self.body_pose(h),
            None => Pose::identity(),
        }
    }

    /// Object twist `(v_o, ω_o)`: centre-of-mass velocity and angular velocity, world axes.
    pub fn object_twist(&self) -> [f64; 6] {
        let Some(h) = self.object else {
            return [0.0; 6];
        };
        let (v, w) = match self.object_link {
            Some((mb, link)) => self.link_velocity(mb, link),
            None => {
                let rb = &self.world.bodies[h];
                (rb.linvel(), rb.angvel())
            }
        };
        [v.x, v.y, v.z, w.x, w.y, w.z]
    }

    /// Tool pose `X_W_tool,i` of arm `i`.
    pub fn tool_pose(&self, i: usize) -> Pose {
        let (h, placement) = self.tools[i];
        pose_from_r(&(self.raw_pose(h) * placement))
    }

    /// Weld error per arm `(|p_E − p_g|, |log(R_E R_gᵀ)|)` between the tool pose and the pose the
    /// grasp demands, `X_W_O · G_i` (m, rad).
    pub fn weld_errors(&self, out: &mut [(f64, f64)]) {
        let x_o = self.object_pose();
        for (i, o) in out.iter_mut().enumerate().take(self.n_arms) {
            *o = pose_error(&self.tool_pose(i), &x_o.compose(&self.grasps[i]));
        }
    }

    /// Largest weld error over the arms `(position m, rotation rad)`.
    pub fn max_weld_error(&self) -> (f64, f64) {
        let x_o = self.object_pose();
        let mut m = (0.0f64, 0.0f64);
        for i in 0..self.n_arms {
            let (p, r) = pose_error(&self.tool_pose(i), &x_o.compose(&self.grasps[i]));
            m = (m.0.max(p), m.1.max(r));
        }
        m
    }

    /// Interaction wrenches over the last step (6k, `(f, n)` per arm: force on the object and
    /// moment about the tool point, world axes, the exact plant's convention). An impulse weld
    /// reports its joint impulse of the last substep over the substep length. With
    /// [`Weld::Multibody`], arm 1's weld is a multibody joint with no constraint force, so its
    /// wrench is derived from the object's Newton–Euler equation,
    /// `W_1 F_1 = M_o ν̇_o + C_o ν_o + G_o − Σ_{i>1} W_i F_i`, with `ν̇_o` the object's mean
    /// acceleration over the step (see [`wrench_is_derived`](Self::wrench_is_derived)).
    pub fn interaction_wrenches(&self) -> &[f64] {
        &self.wrench
    }

    /// Whether arm `i`'s wrench is derived from the object's motion (not a joint impulse).
    pub fn wrench_is_derived(&self, i: usize) -> bool {
        self.object.is_some() && !self.welds.iter().any(|w| w.arm == i)
    }

    /// Advance one step `dt` with the commanded torque `tau` held (saturated at the effort
    /// limits) and the joint disturbance `tau_d` (both Σn).
    pub fn step(&mut self, tau: &[f64], tau_d: &[f64]) -> Result<(), RapierError> {
        self.step_by(self.opts.dt, tau, tau_d)
    }

    /// Advance to `t1` in `n = ⌈(t1 − t)/dt⌉` equal steps of at most `dt` (landing exactly on
    /// `t1`, as the exact plant's RK4 does) with `tau` held; `tau_d(t, out)` fills the joint
    /// disturbance, evaluated at the start of each step. A no-op when `t1` is not later than the
    /// current time. No allocation in this crate (rapier allocates inside its step).
    pub fn advance_to(
        &mut self,
        t1: f64,
        tau: &[f64],
        mut tau_d: impl FnMut(f64, &mut [f64]),
    ) -> Result<(), RapierError> {
        let span = t1 - self.t;
        if span <= 0.0 {
            return Ok(());
        }
        let n = ((span / self.opts.dt) - 1e-9).ceil().max(1.0) as usize;
        let h = span / n as f64;
        let t0 = self.t;
        let mut td = std::mem::take(&mut self.tau_d);
        for k in 0..n {
            tau_d(t0 + k as f64 * h, &mut td);
            let r = self.step_by(h, tau, &td);
            if r.is_err() {
                self.tau_d = td;
                return r;
            }
        }
        self.tau_d = td;
        self.t = t1;
        Ok(())
    }

    /// One step of length `h` (`0 < h ≤ dt`).
    pub fn step_by(&mut self, h: f64, tau: &[f64], tau_d: &[f64]) -> Result<(), RapierError> {
        self.world.integration_parameters.dt = h;
        self.last_h = h;
        for (k, jr) in self.joints.iter().enumerate() {
            let t = tau[k].clamp(-jr.effort, jr.effort) - tau_d[k];
            self.tau_applied[k] = t;
        }
        for jr in &self.joints {
            self.world.bodies[jr.child].reset_torques(false);
        }
        for (k, jr) in self.joints.iter().enumerate() {
            let axis_w = self.world.bodies[jr.child].position().rotation * jr.axis;
            let torque = axis_w * self.tau_applied[k];
            self.world.bodies[jr.child].add_torque(torque, false);
            if let Some(p) = jr.parent {
                self.world.bodies[p].add_torque(-torque, false);
            }
        }
        self.prev_twist = self.object_twist();
        self.world.step();
        self.steps += 1;
        self.t += h;
        self.refresh();
        self.check()
    }

    /// Advance `n` steps with the same held torque.
    pub fn advance(&mut self, tau: &[f64], tau_d: &[f64], n: usize) -> Result<(), RapierError> {
        for _ in 0..n {
            self.step(tau, tau_d)?;
        }
        Ok(())
    }

    fn check(&self) -> Result<(), RapierError> {
        if let Some(k) = self.q.iter().chain(&self.qd).position(|v| !v.is_finite()) {
            return Err(RapierError::Diverged {
                t: self.t,
                reason: format!("joint state entry {k} is not finite"),
            });
        }
        let x = self.object_pose();
        if x.translation.iter().any(|v| !v.is_finite()) {
            return Err(RapierError::Diverged {
                t: self.t,
                reason: "object position is not finite".into(),
            });
        }
        Ok(())
    }

    /// Arm 1's wrench from the object's Newton–Euler equation (see
    /// [`interaction_wrenches`](Self::interaction_wrenches)).
    fn derive_first_wrench(&mut self) {
        let x_o = self.object_pose();
        let nu = self.object_twist();
        let dt = self.last_h;
        let acc: [f64; 6] = std::array::from_fn(|c| (nu[c] - self.prev_twist[c]) / dt);
        let r = x_o.rotation;
        let i_w = r * self.object_inertia * r.transpose();
        let w = Vec3::new(nu[3], nu[4], nu[5]);
        let wd = Vec3::new(acc[3], acc[4], acc[5]);
        // Net wrench about the centre of mass that the grasps must supply.
        let mut f = Vec3::new(acc[0], acc[1], acc[2] + self.gravity) * self.object_mass;
        let mut n = i_w * wd + w.cross(&(i_w * w));
        for i in 1..self.n_arms {
            let o = 6 * i;
            let fi = Vec3::new(self.wrench[o], self.wrench[o + 1], self.wrench[o + 2]);
            let ni = Vec3::new(self.wrench[o + 3], self.wrench[o + 4], self.wrench[o + 5]);
            let rho = r * self.grasps[i].translation;
            f -= fi;
            n -= ni + rho.cross(&fi);
        }
        let rho1 = r * self.grasps[0].translation;
        let n1 = n - rho1.cross(&f);
        self.wrench[..6].copy_from_slice(&[f.x, f.y, f.z, n1.x, n1.y, n1.z]);
    }

    fn raw_pose(&self, h: RigidBodyHandle) -> RPose {
        match self.world.multibody_joints.rigid_body_link(h) {
            Some(l) => *self.world.multibody_joints[l.multibody]
                .link(l.id)
                .expect("link of a known body")
                .local_to_world(),
            None => *self.world.bodies[h].position(),
        }
    }

    fn body_pose(&self, h: RigidBodyHandle) -> Pose {
        pose_from_r(&self.raw_pose(h))
    }

    /// Centre-of-mass velocity and angular velocity of a multibody link from the generalized
    /// velocities and the link's body Jacobian (rapier refreshes the link bodies' velocities
    /// only between substeps).
    fn link_velocity(&self, mb: MultibodyIndex, link: usize) -> (DVec3, DVec3) {
        let m = &self.world.multibody_joints[mb];
        let j = m.body_jacobian(link);
        let v = m.generalized_velocity();
        let mut out = [0.0; 6];
        for (r, o) in out.iter_mut().enumerate() {
            let mut s = 0.0;
            for c in 0..v.len() {
                s += j[(r, c)] * v[c];
            }
            *o = s;
        }
        (
            DVec3::new(out[0], out[1], out[2]),
            DVec3::new(out[3], out[4], out[5]),
        )
    }

    fn refresh(&mut self) {
        for (k, jr) in self.joints.iter().enumerate() {
            let mb = &self.world.multibody_joints[jr.mb];
            let l = mb.link(jr.link).expect("link of a known joint");
            // Revolute joints free the angular x coordinate (index 3 of rapier's 6 coordinates).
            self.q[k] = l.joint().coords()[3];
            self.qd[k] = mb.generalized_velocity()[jr.dof];
        }
        let h_sub = self.last_h / self.opts.solver_iterations as f64;
        for w in &self.welds {
            let Some(j) = self.world.impulse_joints.get(w.handle) else {
                continue;
            };
            let (h1, placement) = self.tools[w.arm];
            // Frame 1 of the joint in the world is the tool frame, frame 2 the grasp frame on the
            // object. The linear rows act along frame 1's axes; the angular rows along the
            // columns of rapier's `diff_conj1_2_tr(q1, q2)` (half the quaternion-error
            // derivative, ≈ ½ R_1 when the weld is closed).
            let frame1 = self.raw_pose(h1) * placement;
            let frame2 = self.raw_pose(self.object.expect("welds need the object"))
                * pose_to_r(&self.grasps[w.arm]);
            let basis = angular_basis(frame1.rotation, frame2.rotation);
            // The stored impulse acts on body 1 (the tool); the object receives its opposite.
            let imp = j.impulses;
            let f = frame1.rotation * DVec3::new(imp[0], imp[1], imp[2]) / -h_sub;
            let n = basis * DVec3::new(imp[3], imp[4], imp[5]) / -h_sub;
            let o = 6 * w.arm;
            self.wrench[o..o + 6].copy_from_slice(&[f.x, f.y, f.z, n.x, n.y, n.z]);
        }
        if self.object_link.is_some() && self.steps > 0 {
            self.derive_first_wrench();
        }
    }
}

/// `(|p_a − p_b|, |log(R_a R_bᵀ)|)`.
pub fn pose_error(a: &Pose, b: &Pose) -> (f64, f64) {
    let ep = (a.translation - b.translation).norm();
    let er = so3_log(&(a.rotation * b.rotation.transpose())).norm();
    (ep, er)
}

/// Rapier's angular constraint axes of a fixed joint between frames with rotations `q1`, `q2`
/// (world): the columns of `diff_conj1_2_tr(q1, q2)` = `Dᵀ`,
/// `D = ½ (v₁v₂ᵀ + w₁w₂ 1 − [v₁w₂ + v₂w₁]× + [v₁]×[v₂]×)`, sign-corrected by `sign(q1·q2)`
/// (rapier 0.36, `utils/rotation_ops.rs` and `joint_constraint_helper.rs`).
fn angular_basis(q1: DQuat, q2: DQuat) -> DMat3 {
    let (v1, v2) = (DVec3::new(q1.x, q1.y, q1.z), DVec3::new(q2.x, q2.y, q2.z));
    let (w1, w2) = (q1.w, q2.w);
    let cross = |v: DVec3| {
        DMat3::from_cols(
            DVec3::new(0.0, v.z, -v.y),
            DVec3::new(-v.z, 0.0, v.x),
            DVec3::new(v.y, -v.x, 0.0),
        )
    };
    let outer = DMat3::from_cols(v1 * v2.x, v1 * v2.y, v1 * v2.z);
    let d = (outer + DMat3::from_diagonal(DVec3::splat(w1 * w2)) - cross(v1 * w2 + v2 * w1)
        + cross(v1) * cross(v2))
        * 0.5;
    let sgn = if q1.dot(q2) < 0.0 { -1.0 } else { 1.0 };
    d.transpose() * sgn
}
