//! What the default run identifies (docs/theory.md §5): the excitation Gramian of the proposed
//! run ([`etcoop_sim::identifiability`]), its identifiable directions, and how the estimate's
//! error in them evolves (the Λ̂(t) figure).
use super::runs::RunResult;
use etcoop_scenario::spec::ControllerSpec;
use etcoop_sim::controllers::adaptation::Adaptation;
use etcoop_sim::controllers::regressor::{Regressor, RegressorKind};
use serde::Serialize;

/// Relative eigenvalue threshold of an identifiable direction.
pub const REL_TOL: f64 = 1e-3;
/// Directions listed in the report.
const LISTED: usize = 12;

/// One eigen-direction of the Gramian.
#[derive(Clone, Debug, Serialize)]
pub struct Direction {
    /// Eigenvalue (Γ-weighted, `Σ PᵀP dt`).
    pub eigenvalue: f64,
    /// The largest components: (parameter, weight).
    pub components: Vec<(String, f64)>,
    /// `|vᵀΓ^{-1/2}Λ̃|` at the start and the end of the run.
    pub error: [f64; 2],
}

/// A named parameter's estimate over time (figure) and its truth.
#[derive(Clone, Debug, Serialize)]
pub struct Track {
    /// Parameter name (`Regressor::names`).
    pub name: String,
    /// True value.
    pub truth: f64,
    /// Estimate at the start and the end.
    pub estimate: [f64; 2],
    /// Estimate per sample.
    #[serde(skip)]
    pub series: Vec<f64>,
}

/// The identifiability report.
#[derive(Clone, Debug, Serialize)]
pub struct Identifiability {
    /// Parameters.
    pub n_params: usize,
    /// Relative threshold.
    pub rel_tol: f64,
    /// Identifiable directions (eigenvalue ≥ rel_tol · largest).
    pub rank: usize,
    /// All eigenvalues, descending.
    pub eigenvalues: Vec<f64>,
    /// The first directions.
    pub directions: Vec<Direction>,
    /// `‖V_rᵀΓ^{-1/2}Λ̃‖` at t = 0, 2 s and the end.
    pub error_identifiable: [f64; 3],
    /// The rest, `‖(I − V_rV_rᵀ)Γ^{-1/2}Λ̃‖`, at t = 0, 2 s and the end.
    pub error_rest: [f64; 3],
    /// Sample times (figure).
    #[serde(skip)]
    pub t: Vec<f64>,
    /// Identifiable-subspace error per sample (figure).
    #[serde(skip)]
    pub series_identifiable: Vec<f64>,
    /// The rest per sample (figure).
    #[serde(skip)]
    pub series_rest: Vec<f64>,
    /// Named estimates.
    pub tracks: Vec<Track>,
}

/// Parameters drawn in the figure.
const TRACKED: [&str; 8] = [
    "m_o", "I_o", "m1_1", "m1_2", "m1_3", "bias1_1", "fc1_1", "cos1_1_2",
];

/// Analyse the proposed run (with its estimates) of scenario `base` + `sets`.
pub fn analyse(base: &str, sets: &[String], run: &RunResult) -> Result<Identifiability, String> {
    let (Some(trace), Some(est)) = (&run.trace, &run.estimates) else {
        return Err("the proposed run has no trace or estimates".into());
    };
    let c = etcoop_scenario::load(base, sets).map_err(|e| e.to_string())?;
    let (terms, adapt_p, kind) = match &c.spec.controller {
        ControllerSpec::Ab(p) | ControllerSpec::Auab(p) | ControllerSpec::Proposed(p) => (
            c.terms(&p.regressor_terms),
            p.adaptation.clone(),
            p.regressor,
        ),
        _ => return Err("the base controller is not of the backstepping family".into()),
    };
    if kind != RegressorKind::Cooperative {
        return Err("the lumped regressor has no physical parameters".into());
    }
    let belief = c.belief_model();
    let mut reg = Regressor::new(kind, &terms, &belief);
    let truth = reg.parameters(&c.model, Some(&c.spec.disturbance));
    let adapt = Adaptation::new(
        &adapt_p,
        &reg,
        &reg.parameters(&belief, None),
        belief.n_joints(),
    );
    let dt = c.run.sample_time;
    let ex =
        etcoop_sim::identifiability::excitation(trace, &belief, &mut reg, adapt.gamma(), dt, 0.0)
            .map_err(|e| e.to_string())?;
    let rank = ex.rank(REL_TOL);
    let t = trace.column("t").unwrap_or_default();
    let n = est.len().min(t.len());
    let (mut si, mut sr) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for e in &est[..n] {
        let (a, b) = ex.split_error(rank, e, &truth);
        si.push(a);
        sr.push(b);
    }
    let at = |s: &[f64], time: f64| {
        let k = t
            .iter()
            .position(|&x| x >= time - 1e-9)
            .unwrap_or(n - 1)
            .min(n - 1);
        s[k]
    };
    let names = reg.names().to_vec();
    let z = |e: &[f64]| -> Vec<f64> {
        (0..truth.len())
            .map(|c| {
                let g = ex.gamma_sqrt[c];
                if g > 0.0 {
                    (truth[c] - e[c]) / g
                } else {
                    0.0
                }
            })
            .collect()
    };
    let (z0, z1) = (z(&est[0]), z(&est[n - 1]));
    let directions = (0..LISTED.min(names.len()))
        .map(|i| {
            let v = ex.eigenvectors.column(i);
            let mut comp: Vec<(String, f64)> = names
                .iter()
                .enumerate()
                .map(|(r, nm)| (nm.clone(), v[r]))
                .collect();
            comp.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
            comp.truncate(4);
            for c in &mut comp {
                c.1 = (c.1 * 1e3).round() / 1e3;
            }
            let pr = |zz: &[f64]| {
                zz.iter()
                    .zip(v.iter())
                    .map(|(a, b)| a * b)
                    .sum::<f64>()
                    .abs()
            };
            Direction {
                eigenvalue: ex.eigenvalues[i],
                components: comp,
                error: [pr(&z0), pr(&z1)],
            }
        })
        .collect();
    let tracks = TRACKED
        .iter()
        .filter_map(|name| {
            let i = names.iter().position(|x| x == name)?;
            let series: Vec<f64> = est[..n].iter().map(|e| e[i]).collect();
            Some(Track {
                name: name.to_string(),
                truth: truth[i],
                estimate: [series[0], series[n - 1]],
                series,
            })
        })
        .collect();
    Ok(Identifiability {
        n_params: names.len(),
        rel_tol: REL_TOL,
        rank,
        eigenvalues: ex.eigenvalues.clone(),
        directions,
        error_identifiable: [si[0], at(&si, 2.0), si[n - 1]],
        error_rest: [sr[0], at(&sr, 2.0), sr[n - 1]],
        t: t[..n].to_vec(),
        series_identifiable: si,
        series_rest: sr,
        tracks,
    })
}
