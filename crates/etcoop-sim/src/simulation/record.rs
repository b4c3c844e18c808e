//! One trace row: which columns a run has ([`trace_columns`], documented in docs/outputs.md)
//! and how a row is filled from the plant state and the loop's signals.
use crate::controllers::Reference;
use crate::plant::Plant;

/// Column names of the trace for a plant with these arm joint counts.
pub fn trace_columns(dofs: &[usize], with_reference: bool, with_signals: bool) -> Vec<String> {
    columns(
        &["px", "pz", "phi", "vx", "vz", "wphi"],
        &["x", "z", "m"],
        dofs,
        with_reference,
        with_signals,
    )
}

/// The columns of either plant: `t`, the object's (`object`), the reference of the task
/// `(p_x, p_z, φ)` when there is one, joints and torques, wrenches and internal wrenches per
/// arm with the components `wrench_axes`, residual, `sent`, `held_seq` (and `V`, `D`).
fn columns(
    object: &[&str],
    wrench_axes: &[&str],
    dofs: &[usize],
    with_reference: bool,
    with_signals: bool,
) -> Vec<String> {
    let mut c: Vec<String> = std::iter::once("t")
        .chain(object.iter().copied())
        .map(|s| s.to_string())
        .collect();
    if with_reference {
        for s in ["pxd", "pzd", "phid", "epx", "epz", "ephi"] {
            c.push(s.into());
        }
    }
    for prefix in ["q", "qd", "tau"] {
        for (a, &n) in dofs.iter().enumerate() {
            for j in 0..n {
                c.push(format!("{prefix}{}_{}", a + 1, j + 1));
            }
        }
    }
    for prefix in ["F", "FI"] {
        for a in 0..dofs.len() {
            for s in wrench_axes {
                c.push(format!("{prefix}{}_{s}", a + 1));
            }
        }
    }
    c.push("residual".into());
    c.push("sent".into());
    c.push("held_seq".into());
    if with_signals {
        c.push("V".into());
        c.push("D".into());
    }
    c
}

/// What goes into one trace row besides the plant state.
pub(crate) struct Record<'a> {
    pub t: f64,
    pub r: Option<&'a Reference>,
    pub tau: &'a [f64],
    pub f_int: &'a [f64],
    /// Transmissions since the previous row (more than 1 only with continuous evaluation).
    pub sent: u32,
    pub held: Option<u64>,
    pub sig: Option<(f64, f64)>,
}

/// Fill `row` from the plant's last evaluation (`plant.ws`) and `rec`.
pub(crate) fn fill_row(row: &mut [f64], plant: &Plant, y: &[f64], rec: &Record) {
    let (q, qd, xo, xod) = plant.split(y);
    let object = [xo[0], xo[1], xo[2], xod[0], xod[1], xod[2]];
    let tail = Tail {
        q,
        qd,
        wrench: &plant.ws.wrench,
        residual: plant.constraint_residual(),
    };
    put_row(row, rec, &object, [xo[0], xo[1], xo[2]], &tail);
}

/// Column names of the trace of a spatial plant (docs/outputs.md): time; the object's position,
/// orientation (unit quaternion, and `phi = atan2(R_zx, R_xx)`, the angle of its x axis above
/// the horizontal, which is the planar φ when the object stays in the x–z plane) and twist; the
/// reference columns of the x–z task `(p_x, p_z, φ)` when there is one; joints; 6-D wrenches
/// `F{a}_{x,y,z,mx,my,mz}` and internal wrenches `FI{a}_…`; residual, `sent`, `held_seq`
/// (and `V`, `D`).
pub fn spatial_trace_columns(
    dofs: &[usize],
    with_reference: bool,
    with_signals: bool,
) -> Vec<String> {
    columns(
        &[
            "px", "py", "pz", "quat_w", "quat_x", "quat_y", "quat_z", "phi", "vx", "vy", "vz",
            "wx", "wy", "wz",
        ],
        &["x", "y", "z", "mx", "my", "mz"],
        dofs,
        with_reference,
        with_signals,
    )
}

/// Fill `row` for a spatial plant from its last evaluation and `rec`.
pub(crate) fn fill_row_spatial(
    row: &mut [f64],
    plant: &crate::spatial_plant::SpatialPlant,
    y: &[f64],
    rec: &Record,
) {
    let (q, qd, x, nu) = plant.split(y);
    let quat = plant.quaternion(y);
    let r = x.rotation;
    let p = x.translation;
    let phi = r[(2, 0)].atan2(r[(0, 0)]);
    let object = [
        p.x, p.y, p.z, quat[0], quat[1], quat[2], quat[3], phi, nu[0], nu[1], nu[2], nu[3], nu[4],
        nu[5],
    ];
    let tail = Tail {
        q,
        qd,
        wrench: &plant.ws.wrench,
        residual: plant.constraint_residual(),
    };
    put_row(row, rec, &object, [p.x, p.z, phi], &tail);
}

/// The plant's part of the columns after the reference.
struct Tail<'a> {
    q: &'a [f64],
    qd: &'a [f64],
    wrench: &'a [f64],
    residual: f64,
}

/// One row of either plant: `t`, the object's values, the reference of the task `x`, the tail;
/// every −0 written as 0, so identical runs print identically whatever the sign of a zero.
fn put_row(row: &mut [f64], rec: &Record, object: &[f64], x: [f64; 3], tail: &Tail) {
    let mut i = 0;
    let mut put = |v: f64| {
        row[i] = if v == 0.0 { 0.0 } else { v };
        i += 1;
    };
    put(rec.t);
    object.iter().for_each(|v| put(*v));
    put_reference(&mut put, rec, x);
    put_tail(&mut put, tail, rec);
}

/// The reference columns of the task `(p_x, p_z, φ)`, when there is a reference: `x_d`, then
/// `x_d − x` with the angle's difference wrapped.
fn put_reference(put: &mut impl FnMut(f64), rec: &Record, x: [f64; 3]) {
    if let Some(r) = rec.r {
        r.x.iter().for_each(|v| put(*v));
        for c in 0..3 {
            let e = r.x[c] - x[c];
            put(if c == 2 {
                etcoop_model::wrap_angle(e)
            } else {
                e
            });
        }
    }
}

/// The columns after the object's, the same for both plants: joints, torques, wrenches and
/// internal wrenches, residual, `sent`, `held_seq` (and `V`, `D`).
fn put_tail(put: &mut impl FnMut(f64), tail: &Tail, rec: &Record) {
    tail.q
        .iter()
        .chain(tail.qd)
        .chain(rec.tau)
        .for_each(|v| put(*v));
    tail.wrench.iter().chain(rec.f_int).for_each(|v| put(*v));
    put(tail.residual);
    put(rec.sent as f64);
    put(rec.held.map(|s| s as f64).unwrap_or(0.0));
    if let Some((v, d)) = rec.sig {
        put(v);
        put(d);
    }
}
