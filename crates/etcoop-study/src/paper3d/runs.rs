//! The runs of the 3-D study, as data, and the 3-D quantities measured on each ([`Spatial`]).
use crate::run::RunResult;
use etcoop_sim::trace::Trace;
use serde::Serialize;

/// A run of the study, as data: the run itself and what it is (table columns).
#[derive(Clone, Debug)]
pub struct Def {
    /// Run name.
    pub name: &'static str,
    /// Display label.
    pub label: &'static str,
    /// Its own overrides.
    pub sets: &'static [&'static str],
    /// Engine (`exact`, `rapier`).
    pub engine: &'static str,
}

const RAPIER: &str = r#"plant.engine="rapier""#;
const TT: &str = r#"trigger={kind="tt"}"#;
const NO_ADAPT: &str = "controller.adaptation.payload=0";

/// The runs, in table order (exact plant first, then rapier).
pub const DEFS: [Def; 8] = [
    Def {
        name: "proposed",
        label: "proposed (ET), exact",
        sets: &[],
        engine: "exact",
    },
    Def {
        name: "tt",
        label: "TT, exact",
        sets: &[TT],
        engine: "exact",
    },
    Def {
        name: "adaptation-off",
        label: "adaptation off, exact",
        sets: &[NO_ADAPT],
        engine: "exact",
    },
    Def {
        name: "payload-known",
        label: "payload known, exact",
        sets: &["belief.object_mass=1", "belief.object_inertia=1"],
        engine: "exact",
    },
    Def {
        name: "wrist-servo",
        label: "wrist-servo mode, exact",
        sets: &[r#"controller.mode="wrist-servo""#],
        engine: "exact",
    },
    Def {
        name: "dt0.01",
        label: "0.01 s sampling, exact",
        sets: &["sample_time=0.01"],
        engine: "exact",
    },
    Def {
        name: "rapier",
        label: "proposed (ET), rapier",
        sets: &[RAPIER],
        engine: "rapier",
    },
    Def {
        name: "rapier-adaptation-off",
        label: "adaptation off, rapier",
        sets: &[RAPIER, NO_ADAPT],
        engine: "rapier",
    },
];

/// The 3-D quantities of one run, from its trace (after the window unless named otherwise).
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct Spatial {
    /// Run name.
    pub name: String,
    /// Engine (`exact`, `rapier`).
    pub engine: String,
    /// Controller sampling period, s.
    pub sample_time_s: f64,
    /// Max |e| of p_x, p_z (m), pitch φ and roll ϱ (rad) after the window.
    pub max_error_after_window: [f64; 4],
    /// IAV of the same over the whole run (m·s, rad·s).
    pub iav_error: [f64; 4],
    /// Max |p_y| after the window (out of the x–z plane), m.
    pub max_py_after_window_m: f64,
    /// RMS over both arms and samples after the window of the internal force (x, y, z), N.
    pub internal_force_rms_after_window: f64,
    /// The same of the internal moment (x, y, z), N·m.
    pub internal_moment_rms_after_window: f64,
}

/// The roll ϱ about the object's own x axis, from `R_o = R_y(−φ) R_x(ϱ)` (docs/theory.md §12):
/// `ϱ = atan2(R_zy, R_zz)`.
pub fn roll_of_quaternion(q: [f64; 4]) -> f64 {
    let r = etcoop_model::spatial::se3::quat_to_rotation(q);
    r[(2, 1)].atan2(r[(2, 2)])
}

/// The roll column of a spatial trace (`None`: not a spatial trace).
pub fn roll_column(tr: &Trace) -> Option<Vec<f64>> {
    let c = ["quat_w", "quat_x", "quat_y", "quat_z"].map(|n| tr.col_index(n));
    let c = [c[0]?, c[1]?, c[2]?, c[3]?];
    Some(
        (0..tr.nrows())
            .map(|r| {
                let row = tr.row(r);
                roll_of_quaternion(c.map(|i| row[i]))
            })
            .collect(),
    )
}

/// The 3-D quantities of a run with a spatial trace.
pub fn spatial(r: &RunResult, engine: &str) -> Option<Spatial> {
    let tr = r.trace.as_ref()?;
    let m = r.metrics.as_ref()?;
    let dt = r.summary.as_ref().map(|s| s.sample_time_s)?;
    let window = m.window_s;
    let t = tr.column("t")?;
    let roll = roll_column(tr)?;
    let err: Vec<Vec<f64>> = ["epx", "epz", "ephi"]
        .iter()
        .map(|c| tr.column(c))
        .collect::<Option<Vec<_>>>()?
        .into_iter()
        .chain([roll.iter().map(|v| -v).collect()])
        .collect();
    let py = tr.column("py")?;
    let fi = |s: &[&str]| -> Vec<usize> {
        (1..=2)
            .flat_map(|a| s.iter().map(move |c| format!("FI{a}_{c}")))
            .filter_map(|n| tr.col_index(&n))
            .collect()
    };
    let (force, moment) = (fi(&["x", "y", "z"]), fi(&["mx", "my", "mz"]));
    let mut s = Spatial {
        name: r.name.clone(),
        engine: engine.into(),
        sample_time_s: dt,
        ..Default::default()
    };
    let (mut f2, mut m2, mut nf, mut nm) = (0.0, 0.0, 0usize, 0usize);
    for (i, &ti) in t.iter().enumerate() {
        let after = ti >= window - 1e-12;
        for k in 0..4 {
            let e = err[k][i].abs();
            s.iav_error[k] += e * dt;
            if after {
                s.max_error_after_window[k] = s.max_error_after_window[k].max(e);
            }
        }
        if after {
            s.max_py_after_window_m = s.max_py_after_window_m.max(py[i].abs());
            let row = tr.row(i);
            f2 += force.iter().map(|&c| row[c] * row[c]).sum::<f64>();
            m2 += moment.iter().map(|&c| row[c] * row[c]).sum::<f64>();
            nf += force.len();
            nm += moment.len();
        }
    }
    s.internal_force_rms_after_window = if nf > 0 { (f2 / nf as f64).sqrt() } else { 0.0 };
    s.internal_moment_rms_after_window = if nm > 0 { (m2 / nm as f64).sqrt() } else { 0.0 };
    Some(s)
}

fn engine_of(name: &str) -> &'static str {
    DEFS.iter()
        .find(|d| d.name == name)
        .map(|d| d.engine)
        .unwrap_or("exact")
}

/// The 3-D quantities of a run of the study (its engine from [`DEFS`]).
pub fn sp(r: &RunResult) -> Option<Spatial> {
    spatial(r, engine_of(&r.name))
}

/// Max |e| after the window of coordinate `k` (p_x, p_z, φ, ϱ) of a run of the study.
pub fn err_k(r: &RunResult, k: usize) -> Option<f64> {
    sp(r).map(|s| s.max_error_after_window[k])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roll_of_a_known_rotation() {
        // R = R_y(−φ) R_x(ϱ) with φ = 0.3, ϱ = −0.2, as a quaternion q_y(−φ) ⊗ q_x(ϱ).
        let (phi, rho) = (0.3f64, -0.2f64);
        let qy = [(-phi / 2.0).cos(), 0.0, (-phi / 2.0).sin(), 0.0];
        let qx = [(rho / 2.0).cos(), (rho / 2.0).sin(), 0.0, 0.0];
        let m = |a: [f64; 4], b: [f64; 4]| {
            [
                a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
            ]
        };
        let q = m(qy, qx);
        assert!((roll_of_quaternion(q) - rho).abs() < 1e-14);
        // The trace's φ column of the same pose: atan2(R_zx, R_xx).
        let r = etcoop_model::spatial::se3::quat_to_rotation(q);
        assert!((r[(2, 0)].atan2(r[(0, 0)]) - phi).abs() < 1e-14);
    }
}
