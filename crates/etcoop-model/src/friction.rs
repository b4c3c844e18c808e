//! The joint friction law, one for every joint of every plant (the planar `Link` and the
//! spatial `SpatialBody` carry the same three parameters and call this function; the rapier
//! engine maps `b` to its joint damping and `f_c` to its dry friction, docs/theory.md §12):
//!
//! `B(q̇) = b q̇ + f_c tanh(q̇/ω_c)`
//!
//! with viscous coefficient `b` (N·m·s/rad), Coulomb level `f_c` (N·m) and velocity scale `ω_c`
//! (rad/s) of the smoothed sign, which keeps the plant Lipschitz for RK4. The torque opposes the
//! motion and dissipates `q̇ B(q̇) ≥ 0` (docs/theory.md §2).

/// Joint friction torque `b q̇ + f_c tanh(q̇/ω_c)`, N·m (`ω_c` is not read when `f_c = 0`).
#[inline]
pub fn joint_friction_torque(b: f64, f_c: f64, omega_c: f64, qd: f64) -> f64 {
    let mut t = b * qd;
    if f_c > 0.0 {
        t += f_c * (qd / omega_c).tanh();
    }
    t
}
