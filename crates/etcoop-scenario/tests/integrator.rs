//! `plant.integrator = "dopri5"` (adaptive Dormand–Prince 5(4), docs/theory.md §11 "Speed"):
//! against the 1 ms RK4 reference on the passive planar and spatial runs, against a converged
//! solution, on an oscillator with a closed-form solution, and the field errors.
use etcoop_sim::error::SimError;
use etcoop_sim::integrator::{Method, OdePlant, Rk4};

fn sets(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// Run a built-in with `--set`s; the trace's `cols` and the summary's plant steps.
fn run(name: &str, extra: &[&str], cols: &[&str]) -> (Vec<Vec<f64>>, u64, f64) {
    let c = etcoop_scenario::load(name, &sets(extra)).expect("loads");
    let (out, _) = c.run().expect("starts");
    assert!(
        !out.summary.diverged,
        "{name} {extra:?} diverged: {:?}",
        out.summary.divergence_reason
    );
    let v = cols
        .iter()
        .map(|n| out.trace.column(n).unwrap_or_else(|| panic!("column {n}")))
        .collect();
    let res = out.trace.column("residual").unwrap();
    (
        v,
        out.summary.plant_steps,
        res.iter().cloned().fold(0.0, f64::max),
    )
}

fn max_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
        .fold(0.0, f64::max)
}

const DP5: [&str; 3] = [
    "plant_step=0.01",
    "plant.integrator=dopri5",
    "plant.tolerance=1e-6",
];

#[test]
fn planar_passive_dopri5_within_1e6_m_of_the_1ms_rk4_reference() {
    let cols = ["px", "pz", "phi"];
    // The reference: RK4 at 1 ms (the default step policy gives this run 2.5 ms).
    let (r, rs, _) = run("paper-passive", &["plant_step=0.001"], &cols);
    let (c, cs, cres) = run("paper-passive", &DP5, &cols);
    let (f, _, _) = run(
        "paper-passive",
        &[
            "plant_step=0.01",
            "plant.integrator=dopri5",
            "plant.tolerance=1e-12",
        ],
        &cols,
    );
    let d = max_diff(&r, &c);
    let d_ref = max_diff(&r, &f);
    let d_conv = max_diff(&c, &f);
    println!(
        "paper-passive 1 s: dopri5(1e-6) vs RK4 1 ms {d:.3e}, RK4 1 ms vs converged {d_ref:.3e}, \
         dopri5(1e-6) vs converged {d_conv:.3e}; steps {cs} vs {rs}; residual {cres:.3e} m"
    );
    assert_eq!(rs, 1000);
    assert!(d <= 1e-6, "deviation {d:e} m");
    assert!(
        cs * 6 < rs * 4 / 2,
        "{cs} DP5 steps do not halve the evaluations"
    );
    assert!(cres <= 1e-7, "residual {cres:e}");
    // The converged solution is closer to the 1 ms RK4 run than to the 1e-6 run or about
    // as close: DP5 at 1e-12 is the accurate one, both others approximate it.
    assert!(d_ref <= 1e-7, "RK4 1 ms vs converged {d_ref:e}");
}

#[test]
fn spatial_passive_dopri5_within_1e6_m_of_the_1ms_rk4_reference() {
    let cols = ["px", "py", "pz", "quat_w", "quat_x", "quat_y", "quat_z"];
    let extra = ["duration=0.5"];
    let (r, rs, _) = run("paper-3d-passive", &extra, &cols);
    let dp: Vec<&str> = extra.iter().chain(DP5.iter()).cloned().collect();
    let (c, cs, cres) = run("paper-3d-passive", &dp, &cols);
    let d = max_diff(&r[..3], &c[..3]);
    println!("paper-3d-passive 0.5 s: dopri5(1e-6) vs RK4 1 ms {d:.3e} m; steps {cs} vs {rs}; residual {cres:.3e} m");
    assert!(d <= 1e-6, "deviation {d:e} m");
    assert!(cres <= 1e-7, "residual {cres:e}");
    for k in 0..c[3].len() {
        let n: f64 = (3..7).map(|j| c[j][k] * c[j][k]).sum::<f64>().sqrt();
        assert!((n - 1.0).abs() <= 1e-14, "|quat| = {n}");
    }
    assert!(cs < rs, "{cs} steps");
}

/// `y'' = −ω² y` with `y(0) = 1, y'(0) = 0`.
struct Oscillator {
    w2: f64,
    evals: u64,
}

impl OdePlant for Oscillator {
    fn derivative(
        &mut self,
        _t: f64,
        y: &[f64],
        _tau: &[f64],
        dy: &mut [f64],
    ) -> Result<(), SimError> {
        self.evals += 1;
        dy[0] = y[1];
        dy[1] = -self.w2 * y[0];
        Ok(())
    }
    fn evaluate(&mut self, _t: f64, _y: &[f64], _tau: &[f64]) -> Result<(), SimError> {
        self.evals += 1;
        Ok(())
    }
    fn constraint_residual(&self) -> f64 {
        0.0
    }
    fn check(&mut self, _t: f64, _y: &[f64]) -> Result<(), SimError> {
        Ok(())
    }
}

/// Integrate over `[0, 10]` in 0.37 s event intervals; the largest error against `cos ωt`.
fn oscillator(method: Method, h: f64) -> (f64, u64, u64) {
    let w = 3.0;
    let mut p = Oscillator {
        w2: w * w,
        evals: 0,
    };
    let mut rk = Rk4::with_method(2, h, method);
    let mut y = [1.0, 0.0];
    let mut t = 0.0;
    let mut err = 0.0f64;
    let mut k = 0;
    while t < 10.0 {
        k += 1;
        let t1 = (k as f64 * 0.37).min(10.0);
        rk.integrate(&mut p, t, t1, &mut y, &[]).unwrap();
        t = t1;
        err = err
            .max((y[0] - (w * t).cos()).abs())
            .max((y[1] + w * (w * t).sin()).abs() / w);
    }
    (err, rk.steps, p.evals)
}

#[test]
fn dopri5_meets_its_tolerance_on_an_oscillator_and_converges() {
    let mut last = f64::INFINITY;
    for tol in [1e-4, 1e-6, 1e-8, 1e-10] {
        let (err, steps, evals) = oscillator(Method::Dopri5 { tolerance: tol }, 0.37);
        println!("tol {tol:e}: error {err:.3e} over 10 s, {steps} steps, {evals} evaluations");
        // Global error over ~5 periods: within 100 × the per-step tolerance.
        assert!(err <= 100.0 * tol, "tol {tol:e}: error {err:e}");
        assert!(err < last, "no convergence at {tol:e}");
        last = err;
    }
    let (e_rk, _, ev_rk) = oscillator(Method::Rk4, 0.01);
    let (e_dp, _, ev_dp) = oscillator(Method::Dopri5 { tolerance: 1e-8 }, 0.37);
    println!(
        "RK4 h = 0.01: {e_rk:.3e} with {ev_rk} evaluations; DP5 1e-8: {e_dp:.3e} with {ev_dp}"
    );
    assert!(e_dp < e_rk && ev_dp < ev_rk);
    // Deterministic grid: the same run twice gives the same bits.
    let a = oscillator(Method::Dopri5 { tolerance: 1e-7 }, 0.37);
    let b = oscillator(Method::Dopri5 { tolerance: 1e-7 }, 0.37);
    assert_eq!(a.0.to_bits(), b.0.to_bits());
    assert_eq!((a.1, a.2), (b.1, b.2));
}

#[test]
fn integrator_fields_are_checked_by_name() {
    for (set, needle) in [
        ("plant.tolerance=0", "plant.tolerance"),
        ("plant.tolerance=1", "plant.tolerance"),
        ("plant.tolerance=nan", "plant.tolerance"),
        ("plant.integrator=\"euler\"", "plant.integrator"),
    ] {
        let e = etcoop_scenario::load("paper-passive", &sets(&[set]))
            .err()
            .unwrap_or_else(|| panic!("{set} accepted"));
        let msg = e.to_string();
        assert!(msg.contains(needle), "{set}: {msg}");
    }
    // The default is RK4, unchanged.
    let c = etcoop_scenario::load("paper-passive", &[]).unwrap();
    assert_eq!(c.run.integrator, Method::Rk4);
}
