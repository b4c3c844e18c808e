//! What `etcoop dynamics` and `etcoop export-urdf` show of a compiled scenario, shared by the CLI
//! and the Python bindings (`etcoop.dynamics`, `etcoop.Model.dynamics`, `etcoop.export_urdf`):
//! one arm's dynamics at a joint state, and one arm's URDF, with the argument checks both front
//! ends make. Each front end names its arguments in the errors (`--arm`, `--q`, `--qd` on the
//! command line; `arm`, `q`, `qd` in Python) through [`ArgNames`].
use etcoop_model::spatial::{SpatialArm, SpatialSystem};
use etcoop_model::{ArmModel, SystemModel};
use nalgebra::DMatrix;

/// How the caller names the arm, q and q̇ arguments in its error messages.
#[derive(Debug, Clone, Copy)]
pub struct ArgNames {
    /// The 1-based arm index.
    pub arm: &'static str,
    /// The joint positions.
    pub q: &'static str,
    /// The joint velocities.
    pub qd: &'static str,
}

/// The command line's names: `--arm`, `--q`, `--qd`.
pub const CLI_ARGS: ArgNames = ArgNames {
    arm: "--arm",
    q: "--q",
    qd: "--qd",
};

/// The Python bindings' names: `arm`, `q`, `qd`.
pub const PY_ARGS: ArgNames = ArgNames {
    arm: "arm",
    q: "q",
    qd: "qd",
};

/// A bad argument of [`arm_dynamics`] / [`arm_urdf`]; the message names the argument and value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ArgError(pub String);

/// One arm's dynamics at `(q, q̇)`, as `etcoop dynamics --json` prints them.
#[derive(Debug, Clone)]
pub struct ArmDynamics {
    /// The 1-based arm index.
    pub arm: usize,
    /// The arm's name.
    pub name: String,
    /// Joint positions.
    pub q: Vec<f64>,
    /// Joint velocities (zeros when not given).
    pub qd: Vec<f64>,
    /// Tool pose: planar (x, z, φ); spatial (x, y, z, q_w, q_x, q_y, q_z), the unit quaternion.
    pub tool_pose: Vec<f64>,
    /// The tool's rotation matrix (spatial arms only).
    pub tool_rotation: Option<DMatrix<f64>>,
    /// Joint-space inertia M(q).
    pub mass: DMatrix<f64>,
    /// Christoffel-consistent Coriolis matrix C(q, q̇).
    pub coriolis: DMatrix<f64>,
    /// Gravity torque G(q).
    pub gravity: Vec<f64>,
    /// Tool Jacobian: 3 × n planar (x, z, φ); 6 × n spatial (rows v_x, v_y, v_z, ω_x, ω_y, ω_z,
    /// world axes at the tool point).
    pub jac: DMatrix<f64>,
    /// J̇ q̇ (3 planar, 6 spatial).
    pub jdot_qd: Vec<f64>,
}

fn arm_index(arm: usize, n_arms: usize, names: ArgNames) -> Result<usize, ArgError> {
    if arm == 0 || arm > n_arms {
        return Err(ArgError(format!(
            "{} {arm}: the scenario has arms 1..={n_arms}",
            names.arm
        )));
    }
    Ok(arm - 1)
}

fn planar_arm(model: &SystemModel, arm: usize, names: ArgNames) -> Result<&ArmModel, ArgError> {
    Ok(&model.arms[arm_index(arm, model.n_arms(), names)?])
}

fn spatial_arm(
    model: &SpatialSystem,
    arm: usize,
    names: ArgNames,
) -> Result<&SpatialArm, ArgError> {
    Ok(&model.arms[arm_index(arm, model.n_arms(), names)?])
}

/// `(q, q̇)` of an arm with `n` joints: lengths and finiteness checked; q̇ = 0 when `None`.
fn joints(
    arm: usize,
    n: usize,
    q: &[f64],
    qd: Option<&[f64]>,
    names: ArgNames,
) -> Result<(Vec<f64>, Vec<f64>), ArgError> {
    let count = |what: &str, got: usize| {
        ArgError(format!(
            "{what}: arm {arm} has {n} joints, got {got} values"
        ))
    };
    if q.len() != n {
        return Err(count(names.q, q.len()));
    }
    let qd = qd.map_or_else(|| vec![0.0; n], <[f64]>::to_vec);
    if qd.len() != n {
        return Err(count(names.qd, qd.len()));
    }
    if let Some(v) = q.iter().chain(&qd).find(|v| !v.is_finite()) {
        return Err(ArgError(format!(
            "{}/{}: values must be finite, got {v}",
            names.q, names.qd
        )));
    }
    for (what, values, max, unit) in [
        (names.q, q, MAX_JOINT_ANGLE, "rad"),
        (names.qd, &qd[..], MAX_JOINT_RATE, "rad/s"),
    ] {
        if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| v.abs() > max) {
            return Err(ArgError(format!(
                "{what}: joint {} = {v:e} is out of range: |value| <= {max:e} {unit}",
                i + 1
            )));
        }
    }
    Ok((q.to_vec(), qd))
}

/// Largest |q| [`arm_dynamics`] accepts, rad: 1000 rad is 159 turns, beyond every joint
/// range; the trigonometry stays accurate and nothing overflows.
pub const MAX_JOINT_ANGLE: f64 = 1e3;
/// Largest |q̇| [`arm_dynamics`] accepts, rad/s: 50 times the speed at which a run is declared
/// diverged (200 rad/s); C(q, q̇) and J̇q̇ stay finite for any arm the scenario limits allow.
pub const MAX_JOINT_RATE: f64 = 1e4;

/// Every number of `d` finite, or an error naming the quantity and the inputs (a model whose
/// numbers overflow at this state: the limits of docs/cli.md keep the scenario's own numbers
/// in range, but their products can still exceed `f64`).
fn finite(d: ArmDynamics, names: ArgNames) -> Result<ArmDynamics, ArgError> {
    let bad = |v: &[f64]| v.iter().any(|x| !x.is_finite());
    let rot = d.tool_rotation.as_ref().map_or(&[][..], |r| r.as_slice());
    let quantities: [(&str, &[f64]); 7] = [
        ("the tool pose", &d.tool_pose),
        ("the tool rotation", rot),
        ("M", d.mass.as_slice()),
        ("C", d.coriolis.as_slice()),
        ("G", &d.gravity),
        ("J", d.jac.as_slice()),
        ("Jdot_qd", &d.jdot_qd),
    ];
    if let Some((what, _)) = quantities.iter().find(|(_, v)| bad(v)) {
        return Err(ArgError(format!(
            "arm {} at {} = {:?}, {} = {:?}: {what} is not finite (the model's numbers overflow at this state)",
            d.arm, names.q, d.q, names.qd, d.qd
        )));
    }
    Ok(d)
}

/// Arm `arm` (1-based) of a scenario's system, planar (`spatial = None`) or spatial: M, C, G,
/// the tool Jacobian, J̇q̇ and the tool pose at `(q, q̇)` (q̇ = 0 when `None`).
pub fn arm_dynamics(
    planar: &SystemModel,
    spatial: Option<&SpatialSystem>,
    arm: usize,
    q: &[f64],
    qd: Option<&[f64]>,
    names: ArgNames,
) -> Result<ArmDynamics, ArgError> {
    if let Some(model) = spatial {
        use etcoop_model::spatial::algorithms as sa;
        let a = spatial_arm(model, arm, names)?;
        let (q, qd) = joints(arm, a.dof(), q, qd, names)?;
        let mut d = a.data();
        sa::forward_kinematics::update_kinematics(a, &mut d, &q, &qd);
        sa::jacobian::tool_jacobian(a, &mut d);
        sa::jacobian_derivative::tool_jacobian_derivative(a, &mut d, &qd);
        sa::crba::mass_matrix(a, &mut d);
        sa::coriolis::coriolis_matrix(a, &mut d);
        sa::gravity::gravity_torque(a, &mut d, model.gravity);
        let t = d.tool_pose.translation;
        let quat = etcoop_model::spatial::se3::rotation_to_quat(&d.tool_pose.rotation);
        let r = d.tool_pose.rotation;
        return finite(
            ArmDynamics {
                arm,
                name: a.name.clone(),
                q,
                qd,
                tool_pose: [t.x, t.y, t.z].iter().chain(quat.iter()).copied().collect(),
                tool_rotation: Some(DMatrix::from_fn(3, 3, |i, j| r[(i, j)])),
                gravity: d.gravity.as_slice().to_vec(),
                jdot_qd: d.jdot_qd.to_vec(),
                mass: d.mass,
                coriolis: d.coriolis,
                jac: d.jac,
            },
            names,
        );
    }
    use etcoop_model::algorithms::{
        coriolis::coriolis_matrix, crba::mass_matrix, forward_kinematics::update_kinematics,
        gravity::gravity_torque, jacobian::tool_jacobian,
        jacobian_derivative::tool_jacobian_derivative,
    };
    let a = planar_arm(planar, arm, names)?;
    let (q, qd) = joints(arm, a.dof(), q, qd, names)?;
    let mut d = a.data();
    update_kinematics(a, &mut d, &q, &qd);
    tool_jacobian(a, &mut d);
    tool_jacobian_derivative(a, &mut d, &qd);
    mass_matrix(a, &mut d);
    coriolis_matrix(a, &mut d);
    gravity_torque(a, &mut d, planar.gravity);
    finite(
        ArmDynamics {
            arm,
            name: a.name.clone(),
            q,
            qd,
            tool_pose: d.tool_pose.to_vec(),
            tool_rotation: None,
            gravity: d.gravity.as_slice().to_vec(),
            jdot_qd: d.jdot_qd.to_vec(),
            mass: d.mass,
            coriolis: d.coriolis,
            jac: d.jac,
        },
        names,
    )
}

/// The URDF text of arm `arm` (1-based), as `etcoop export-urdf` writes it.
pub fn arm_urdf(
    planar: &SystemModel,
    spatial: Option<&SpatialSystem>,
    arm: usize,
    names: ArgNames,
) -> Result<String, ArgError> {
    Ok(match spatial {
        Some(s) => etcoop_model::spatial::urdf::spatial_arm_to_urdf(spatial_arm(s, arm, names)?),
        None => etcoop_model::urdf::arm_to_urdf(planar_arm(planar, arm, names)?),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn planar() -> crate::Compiled {
        crate::load("paper", &[]).unwrap()
    }

    #[test]
    fn argument_errors_name_the_argument_and_value() {
        let c = planar();
        let e = arm_dynamics(&c.model, None, 3, &[0.0; 3], None, CLI_ARGS).unwrap_err();
        assert_eq!(e.0, "--arm 3: the scenario has arms 1..=2");
        let e = arm_dynamics(&c.model, None, 0, &[0.0; 3], None, PY_ARGS).unwrap_err();
        assert_eq!(e.0, "arm 0: the scenario has arms 1..=2");
        let e = arm_dynamics(&c.model, None, 1, &[0.0; 2], None, CLI_ARGS).unwrap_err();
        assert_eq!(e.0, "--q: arm 1 has 3 joints, got 2 values");
        let e = arm_dynamics(&c.model, None, 1, &[0.0; 3], Some(&[0.0; 4]), PY_ARGS).unwrap_err();
        assert_eq!(e.0, "qd: arm 1 has 3 joints, got 4 values");
        let e = arm_dynamics(&c.model, None, 2, &[0.0, f64::NAN, 0.0], None, CLI_ARGS).unwrap_err();
        assert_eq!(e.0, "--q/--qd: values must be finite, got NaN");
        let e = arm_urdf(&c.model, None, 5, PY_ARGS).unwrap_err();
        assert_eq!(e.0, "arm 5: the scenario has arms 1..=2");
    }

    #[test]
    fn planar_dynamics_are_the_models() {
        use etcoop_model::algorithms::{crba::mass_matrix, forward_kinematics::update_kinematics};
        let c = planar();
        let (q, qd) = ([0.3, -0.4, 0.2], [0.1, 0.2, -0.3]);
        let d = arm_dynamics(&c.model, None, 2, &q, Some(&qd), CLI_ARGS).unwrap();
        let a = &c.model.arms[1];
        let mut r = a.data();
        update_kinematics(a, &mut r, &q, &qd);
        mass_matrix(a, &mut r);
        assert_eq!(d.mass, r.mass);
        assert_eq!(d.tool_pose, r.tool_pose.to_vec());
        assert_eq!((d.jac.nrows(), d.jac.ncols()), (3, 3));
        assert!(d.tool_rotation.is_none());
        // q̇ = 0 when not given: no Coriolis terms.
        let d0 = arm_dynamics(&c.model, None, 2, &q, None, CLI_ARGS).unwrap();
        assert_eq!(d0.qd, vec![0.0; 3]);
        assert!(d0.coriolis.iter().all(|&v| v == 0.0));
        assert!(d.coriolis.iter().any(|&v| v != 0.0));
    }

    #[test]
    fn spatial_dynamics_have_six_task_rows_and_a_unit_quaternion() {
        let c = crate::load("paper-3d-passive", &[]).unwrap();
        let sp = &c.spatial.as_ref().unwrap().model;
        let q = [0.1, -0.2, 0.3, 0.1, 0.2];
        let d = arm_dynamics(&c.model, Some(sp), 1, &q, None, CLI_ARGS).unwrap();
        assert_eq!((d.jac.nrows(), d.jac.ncols()), (6, 5));
        assert_eq!(d.tool_pose.len(), 7);
        let n: f64 = d.tool_pose[3..].iter().map(|v| v * v).sum();
        assert!((n - 1.0).abs() < 1e-12);
        let r = d.tool_rotation.unwrap();
        assert!((r.transpose() * &r - DMatrix::identity(3, 3)).norm() < 1e-12);
        // M symmetric positive definite.
        assert!((&d.mass - d.mass.transpose()).norm() < 1e-12);
        assert!(d.mass.clone().cholesky().is_some());
        let e = arm_dynamics(&c.model, Some(sp), 1, &q[..3], None, CLI_ARGS).unwrap_err();
        assert_eq!(e.0, "--q: arm 1 has 5 joints, got 3 values");
        assert!(arm_urdf(&c.model, Some(sp), 2, CLI_ARGS)
            .unwrap()
            .contains("<robot"));
    }

    #[test]
    fn states_out_of_range_and_non_finite_results_are_refused() {
        let c = planar();
        let sp3 = crate::load("paper-3d", &[]).unwrap();
        let sp = &sp3.spatial.as_ref().unwrap().model;
        // Unchecked, these would print 32 nulls (q) and a null J̇q̇ (q̇) with success.
        let e = arm_dynamics(&c.model, None, 1, &[1e308; 3], None, CLI_ARGS).unwrap_err();
        assert_eq!(
            e.0,
            "--q: joint 1 = 1e308 is out of range: |value| <= 1e3 rad"
        );
        let e = arm_dynamics(
            &c.model,
            None,
            1,
            &[0.0; 3],
            Some(&[1e200, 0.0, 0.0]),
            PY_ARGS,
        )
        .unwrap_err();
        assert_eq!(
            e.0,
            "qd: joint 1 = 1e200 is out of range: |value| <= 1e4 rad/s"
        );
        let e = arm_dynamics(
            &c.model,
            Some(sp),
            2,
            &[0.0, 0.0, -1001.0, 0.0, 0.0],
            None,
            CLI_ARGS,
        )
        .unwrap_err();
        assert!(e.0.starts_with("--q: joint 3 = -1.001e3"), "{}", e.0);
        // The bounds themselves are fine, and give finite numbers on both kinds of arm.
        let d = arm_dynamics(&c.model, None, 1, &[1e3; 3], Some(&[1e4; 3]), CLI_ARGS).unwrap();
        assert!(d.coriolis.iter().chain(&d.jdot_qd).all(|v| v.is_finite()));
        let d = arm_dynamics(
            &c.model,
            Some(sp),
            1,
            &[-1e3; 5],
            Some(&[-1e4; 5]),
            CLI_ARGS,
        )
        .unwrap();
        assert!(d.coriolis.iter().chain(&d.jdot_qd).all(|v| v.is_finite()));
        // A result that is not finite is an error naming the quantity and the state.
        let mut bad = d.clone();
        bad.jdot_qd[2] = f64::INFINITY;
        let e = finite(bad, CLI_ARGS).unwrap_err();
        assert!(
            e.0.contains("Jdot_qd is not finite") && e.0.contains("--qd = "),
            "{}",
            e.0
        );
        let mut bad = d;
        bad.mass[(1, 1)] = f64::NAN;
        assert!(finite(bad, PY_ARGS)
            .unwrap_err()
            .0
            .contains(": M is not finite"));
    }
}
