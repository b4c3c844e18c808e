//! Typed errors of a simulation run.
use etcoop_model::ModelError;
use thiserror::Error;

/// Why a run stopped early or could not start.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// The model rejected a parameter or a configuration (e.g. unreachable or singular start).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The simulation diverged: state not finite, constraint blow-up, or state out of bounds.
    #[error("diverged at t = {t:.4} s: {reason}")]
    Diverged {
        /// Time of detection, s.
        t: f64,
        /// What was detected.
        reason: String,
    },
    /// An arm reached a singular configuration during the run.
    #[error("singular configuration at t = {t:.4} s: arm {} has smallest singular value {sigma_min:.3e}", arm + 1)]
    Singular {
        /// Time, s.
        t: f64,
        /// Arm index (0-based).
        arm: usize,
        /// Smallest singular value of its Jacobian.
        sigma_min: f64,
    },
    /// Invalid run configuration.
    #[error("{0}")]
    Config(String),
}

/// The error of a failed evaluation of the closed-chain dynamics at time `t`, state `y` and
/// applied torque `tau` (`name(i)` names state component `i`). When the state or the torque is
/// not finite, or is so large that the model overflowed (a Cholesky pivot that is not a number),
/// the run's state diverged: the reason names the quantity and its value instead of the matrix
/// the blown-up state was fed to. Otherwise the model's own message (a genuinely singular
/// matrix at a finite state). Only called on failure: the hot path does not allocate.
pub(crate) fn dynamics_failure(
    t: f64,
    y: &[f64],
    tau: &[f64],
    e: ModelError,
    name: impl Fn(usize) -> String,
) -> SimError {
    let reason = if let Some(i) = y.iter().position(|v| !v.is_finite()) {
        format!("the state diverged: {} is {} (not finite)", name(i), y[i])
    } else if let Some(j) = tau.iter().position(|v| !v.is_finite()) {
        format!(
            "the applied torque diverged: joint {} torque is {} (not finite)",
            j + 1,
            tau[j]
        )
    } else if matches!(e, ModelError::NotPositiveDefinite { pivot, .. } if !pivot.is_finite()) {
        let i = (0..y.len())
            .max_by(|&a, &b| y[a].abs().total_cmp(&y[b].abs()))
            .unwrap_or(0);
        let v = y.get(i).copied().unwrap_or(f64::NAN);
        format!(
            "the state diverged: {} = {v:.3e} overflows the dynamics ({e})",
            name(i)
        )
    } else {
        e.to_string()
    };
    SimError::Diverged { t, reason }
}

/// The name of component `i` of a planar plant's state `[q, q̇, x_o, ẋ_o]` with `nj` joints.
pub(crate) fn planar_state_name(nj: usize, i: usize) -> String {
    const POSE: [&str; 3] = ["p_x", "p_z", "phi"];
    match i {
        i if i < nj => format!("joint angle q[{i}]"),
        i if i < 2 * nj => format!("joint speed qd[{}]", i - nj),
        i if i < 2 * nj + 3 => format!("object pose {}", POSE[i - 2 * nj]),
        i => format!("object velocity d{}/dt", POSE[(i - 2 * nj - 3).min(2)]),
    }
}

/// The name of component `i` of a spatial plant's state `[q, q̇, p, quaternion, ν]` with `nj`
/// joints.
pub(crate) fn spatial_state_name(nj: usize, i: usize) -> String {
    const P: [&str; 3] = ["p_x", "p_y", "p_z"];
    const NU: [&str; 6] = ["v_x", "v_y", "v_z", "w_x", "w_y", "w_z"];
    match i {
        i if i < nj => format!("joint angle q[{i}]"),
        i if i < 2 * nj => format!("joint speed qd[{}]", i - nj),
        i if i < 2 * nj + 3 => format!("object position {}", P[i - 2 * nj]),
        i if i < 2 * nj + 7 => format!("object orientation quaternion[{}]", i - 2 * nj - 3),
        i => format!("object twist {}", NU[(i - 2 * nj - 7).min(5)]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reason(e: SimError) -> String {
        match e {
            SimError::Diverged { reason, .. } => reason,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_blown_up_state_is_named_not_the_mass_matrix() {
        let nan_pivot = || ModelError::NotPositiveDefinite {
            what: "mass matrix",
            row: 0,
            pivot: f64::NAN,
        };
        let name = |i| planar_state_name(3, i);
        let mut y = vec![0.0; 12];
        y[4] = f64::INFINITY;
        let r = reason(dynamics_failure(1.5, &y, &[0.0; 6], nan_pivot(), name));
        assert_eq!(
            r,
            "the state diverged: joint speed qd[1] is inf (not finite)"
        );
        y[4] = 1e200;
        let r = reason(dynamics_failure(1.5, &y, &[0.0; 6], nan_pivot(), name));
        assert!(
            r.starts_with("the state diverged: joint speed qd[1] = 1.000e200"),
            "{r}"
        );
        let r = reason(dynamics_failure(
            0.0,
            &[0.0; 12],
            &[f64::NAN],
            nan_pivot(),
            name,
        ));
        assert!(r.starts_with("the applied torque diverged: joint 1"), "{r}");
        // A genuinely singular matrix at a finite state keeps the model's message.
        let singular = ModelError::NotPositiveDefinite {
            what: "constraint system",
            row: 2,
            pivot: -1e-3,
        };
        let r = reason(dynamics_failure(
            0.0,
            &[0.0; 12],
            &[0.0],
            singular.clone(),
            name,
        ));
        assert_eq!(r, singular.to_string());
        assert_eq!(planar_state_name(3, 11), "object velocity dphi/dt");
        assert_eq!(
            spatial_state_name(5, 13),
            "object orientation quaternion[0]"
        );
        assert_eq!(spatial_state_name(5, 22), "object twist w_z");
    }
}
