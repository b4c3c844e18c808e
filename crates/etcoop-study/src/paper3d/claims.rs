//! The 3-D study's claims as data ([`Check`]s of conditions on its runs, evaluated by
//! [`crate::claim::evaluate_all`]): the targets on both engines, the paper's figures (on rapier,
//! the V-REP analogue), both engines' internal wrenches and whether adaptation helps. Nothing in
//! a verdict is fixed but its bound.
use super::runs::{err_k, sp};
use super::PAPER;
use crate::claim::{
    internal_force_rms, max_error, Check, Cond, Quantity, Source, MEAN_IET, SAVING,
};

/// Targets on the exact plant: max error after 2 s (m, rad).
pub const TARGET_ERROR: f64 = 1e-3;
/// … on rapier.
pub const TARGET_ERROR_RAPIER: f64 = 2e-3;
/// … saving against TT (both engines).
pub const TARGET_SAVING: f64 = 0.8;
/// … mean inter-event time, s (both engines).
pub const TARGET_MEAN_IET_S: f64 = 0.25;
/// … internal-force RMS after 2 s, N (both engines).
pub const TARGET_FI_N: f64 = 1.0;
/// "Adaptation helps": with the payload estimate frozen, the max error after 2 s in each
/// controlled coordinate is at least this multiple of the adaptive run's (the factor of the
/// planar study's `adaptation-matters`).
pub const ADAPTATION_FACTOR: f64 = 2.0;

const E_PX: Quantity = max_error(0, |r| err_k(r, 0));
const E_PZ: Quantity = max_error(1, |r| err_k(r, 1));
const E_PITCH: Quantity = max_error(2, |r| err_k(r, 2));
const E_ROLL: Quantity = max_error(3, |r| err_k(r, 3));
const FI_RMS: Quantity = internal_force_rms(|r| sp(r).map(|s| s.internal_force_rms_after_window));

fn errors_within(run: &str, pos: f64, ang: f64, roll: bool) -> Vec<Cond> {
    let mut c = vec![
        Cond::at_most(run, E_PX, pos),
        Cond::at_most(run, E_PZ, pos),
        Cond::at_most(run, E_PITCH, ang),
    ];
    if roll {
        c.push(Cond::at_most(run, E_ROLL, ang));
    }
    c
}

/// The claims as data (evaluated by [`Check::evaluate`] on the runs).
pub fn checks() -> Vec<Check> {
    let mut v = vec![
        Check::all(
            "errors",
            Source::Target,
            "exact plant, default run: max |e_px|, |e_pz| ≤ 1 mm, |e_φ|, |e_ϱ| ≤ 1 mrad after 2 s",
            errors_within("proposed", TARGET_ERROR, TARGET_ERROR, true),
        ),
        Check::all(
            "saving",
            Source::Target,
            "exact plant, default run: bandwidth saving vs TT ≥ 80 %",
            vec![Cond::at_least("proposed", SAVING, TARGET_SAVING)],
        ),
        Check::all(
            "inter-event",
            Source::Target,
            "exact plant, default run: mean inter-event time ≥ 0.25 s",
            vec![Cond::at_least("proposed", MEAN_IET, TARGET_MEAN_IET_S)],
        ),
        Check::all(
            "rapier-errors",
            Source::Target,
            "rapier, default run: max |e_px|, |e_pz| ≤ 2 mm, |e_φ|, |e_ϱ| ≤ 2 mrad after 2 s",
            errors_within("rapier", TARGET_ERROR_RAPIER, TARGET_ERROR_RAPIER, true),
        ),
        Check::all(
            "rapier-saving",
            Source::Target,
            "rapier, default run: bandwidth saving vs TT ≥ 80 %",
            vec![Cond::at_least("rapier", SAVING, TARGET_SAVING)],
        ),
        Check::all(
            "rapier-inter-event",
            Source::Target,
            "rapier, default run: mean inter-event time ≥ 0.25 s",
            vec![Cond::at_least("rapier", MEAN_IET, TARGET_MEAN_IET_S)],
        ),
        Check::all(
            "internal-wrench",
            Source::Target,
            "internal-force RMS (x, y, z, both arms) after 2 s ≤ 1 N on both engines",
            ["proposed", "rapier"]
                .iter()
                .map(|run| Cond::at_most(run, FI_RMS, TARGET_FI_N))
                .collect(),
        ),
    ];
    for (id, on, off, engine) in [
        (
            "adaptation-helps",
            "proposed",
            "adaptation-off",
            "exact plant",
        ),
        (
            "rapier-adaptation-helps",
            "rapier",
            "rapier-adaptation-off",
            "rapier",
        ),
    ] {
        v.push(Check::all(
            id,
            Source::Target,
            &format!(
                "{engine}, payload unknown: with its adaptation off (controller.adaptation.payload = 0) the max error after 2 s in each of p_x, p_z, φ is ≥ 2× the adaptive run's"
            ),
            [E_PX, E_PZ, E_PITCH]
                .into_iter()
                .map(|q| Cond::ratio_at_least(off, on, q, ADAPTATION_FACTOR))
                .collect(),
        ));
    }
    // The paper's figures, on rapier (the analogue of its V-REP run).
    v.extend([
        Check::all(
            "paper-errors",
            Source::Paper,
            "errors in x, z and orientation within 1 mm (orientation: 1 mrad), on rapier",
            errors_within("rapier", PAPER.max_error_m, PAPER.max_error_m, false),
        ),
        Check::all(
            "paper-inter-event",
            Source::Paper,
            "mean inter-event time 0.21 s (ours ≥ 0.21 s), on rapier",
            vec![Cond::at_least("rapier", MEAN_IET, PAPER.mean_inter_event_s)],
        ),
        Check::all(
            "paper-saving",
            Source::Paper,
            "about 75 % bandwidth saving against TT (ours ≥ 75 %), on rapier",
            vec![Cond::at_least("rapier", SAVING, PAPER.saving)],
        ),
    ]);
    v
}

#[cfg(test)]
mod tests {
    use super::super::runs::DEFS;
    use super::*;

    #[test]
    fn every_claim_names_runs_of_the_study() {
        let names: Vec<&str> = DEFS.iter().map(|d| d.name).collect();
        for c in checks() {
            assert!(!c.conds().is_empty(), "{}", c.id);
            for k in c.conds() {
                for r in k.runs() {
                    assert!(names.contains(&r), "{}: {r}", c.id);
                }
            }
        }
    }
}
