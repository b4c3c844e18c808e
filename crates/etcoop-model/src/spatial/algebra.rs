//! Spatial vector algebra (Featherstone, *Rigid Body Dynamics Algorithms*, 2008, ch. 2) in the
//! **linear-first** order Pinocchio uses, all in world coordinates at the world origin:
//!
//! - motion `m = (v, ω)`: `v` is the velocity of the body point that coincides with the origin;
//! - force `f = (f, n)`: `n` is the moment about the origin;
//! - `m₁ × m₂ = (ω₁ × v₂ + v₁ × ω₂, ω₁ × ω₂)`, `m ×* f = (ω × f, ω × n + v × f)`, so that
//!   `(m×*) = −(m×)ᵀ` and `mᵀ(m' ×* f) = −(m' × m)ᵀ f`;
//! - spatial inertia of a body of mass `m`, centre of mass `c` and rotational inertia `I_c` about
//!   it (world axes): `I = [[m 1, −m[c]×], [m[c]×, I_c − m[c]×[c]×]]`, stored as `(m, h = m c,
//!   I_O = I_c − m[c]×[c]×)`; `I (v, ω) = (m v − h × ω, h × v + I_O ω)`.
use super::se3::{skew, Mat3, Vec3};
use nalgebra::Matrix6;

/// A spatial motion vector `(v, ω)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// Linear part `v` (velocity of the body point at the origin), m/s.
    pub lin: Vec3,
    /// Angular part `ω`, rad/s.
    pub ang: Vec3,
}

/// A spatial force vector `(f, n)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    /// Force `f`, N.
    pub lin: Vec3,
    /// Moment about the origin `n`, N·m.
    pub ang: Vec3,
}

impl Motion {
    /// Zero motion.
    pub fn zero() -> Self {
        Motion::default()
    }
    /// `(v, ω)`.
    pub fn new(lin: Vec3, ang: Vec3) -> Self {
        Motion { lin, ang }
    }
    /// `self + s·k`.
    #[inline]
    pub fn add_scaled(&self, s: &Motion, k: f64) -> Motion {
        Motion {
            lin: self.lin + s.lin * k,
            ang: self.ang + s.ang * k,
        }
    }
    /// `self × m` (motion cross product).
    #[inline]
    pub fn cross(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
            ang: self.ang.cross(&m.ang),
        }
    }
    /// `self ×* f` (force cross product).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            lin: self.ang.cross(&f.lin),
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
        }
    }
    /// `selfᵀ f` (power).
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.lin.dot(&f.lin) + self.ang.dot(&f.ang)
    }
    /// As a 6-vector `(v, ω)`.
    pub fn to_array(&self) -> [f64; 6] {
        [
            self.lin.x, self.lin.y, self.lin.z, self.ang.x, self.ang.y, self.ang.z,
        ]
    }
    /// Velocity of the body point at `p`: `v + ω × p`.
    #[inline]
    pub fn point_velocity(&self, p: &Vec3) -> Vec3 {
        self.lin + self.ang.cross(p)
    }
}

impl Force {
    /// Zero force.
    pub fn zero() -> Self {
        Force::default()
    }
    /// `self + f`.
    #[inline]
    pub fn add(&self, f: &Force) -> Force {
        Force {
            lin: self.lin + f.lin,
            ang: self.ang + f.ang,
        }
    }
}

/// A spatial inertia `(m, h = m c, I_O)` at the world origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// Mass, kg.
    pub mass: f64,
    /// First moment `h = m c`, kg·m.
    pub h: Vec3,
    /// Rotational inertia about the origin `I_O = I_c − m [c]×[c]×`, kg·m².
    pub i_o: Mat3,
}

impl Default for Inertia {
    fn default() -> Self {
        Inertia::zero()
    }
}

impl Inertia {
    /// Zero inertia.
    pub fn zero() -> Self {
        Inertia {
            mass: 0.0,
            h: Vec3::zeros(),
            i_o: Mat3::zeros(),
        }
    }
    /// A body of mass `m`, centre of mass `c`, inertia `i_c` about `c` (world axes).
    #[inline]
    pub fn from_body(m: f64, c: &Vec3, i_c: &Mat3) -> Self {
        let cx = skew(c);
        Inertia {
            mass: m,
            h: c * m,
            i_o: i_c - cx * cx * m,
        }
    }
    /// `I m`.
    #[inline]
    pub fn apply(&self, v: &Motion) -> Force {
        Force {
            lin: v.lin * self.mass - self.h.cross(&v.ang),
            ang: self.h.cross(&v.lin) + self.i_o * v.ang,
        }
    }
    /// `self += o`.
    #[inline]
    pub fn add_assign(&mut self, o: &Inertia) {
        self.mass += o.mass;
        self.h += o.h;
        self.i_o += o.i_o;
    }
    /// As a 6 × 6 matrix in `(v, ω)` order.
    pub fn matrix(&self) -> Matrix6<f64> {
        let hx = skew(&self.h);
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Mat3::identity() * self.mass));
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-hx));
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&hx);
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.i_o);
        m
    }
}

/// `(m×)` as a 6 × 6 matrix: `[[ [ω]×, [v]× ], [0, [ω]×]]`.
pub fn motion_cross_matrix(m: &Motion) -> Matrix6<f64> {
    let wx = skew(&m.ang);
    let vx = skew(&m.lin);
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&wx);
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&vx);
    out.fixed_view_mut::<3, 3>(3, 3).copy_from(&wx);
    out
}

/// `(f ×̄)` as a 6 × 6 matrix, defined by `(f ×̄) m = m ×* f`:
/// `[[0, −[f]×], [−[f]×, −[n]×]]`.
pub fn force_cross_bar_matrix(f: &Force) -> Matrix6<f64> {
    let fx = skew(&f.lin);
    let nx = skew(&f.ang);
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-fx));
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-fx));
    out.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-nx));
    out
}

/// A motion vector as a nalgebra 6-vector.
#[inline]
pub fn motion_vec(m: &Motion) -> nalgebra::Vector6<f64> {
    nalgebra::Vector6::new(m.lin.x, m.lin.y, m.lin.z, m.ang.x, m.ang.y, m.ang.z)
}
