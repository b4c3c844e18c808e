//! Claims: what a study checks, with a verdict computed from its runs.
//!
//! A [`Claim`] is the checked outcome (id, source, statement, what was measured, verdict). A
//! [`Check`] is a claim *as data*: a conjunction of [`Cond`]s, each a [`Quantity`] of one run (or
//! the ratio of that quantity between two runs) against a fixed bound. [`Check::evaluate`] turns
//! it into a [`Claim`] from the runs' results, so a verdict follows the numbers (it flips when a
//! controller improves) and never is written by hand. Studies with claims that are not simple
//! thresholds (fronts, sweeps) build their [`Claim`]s in code with the same type.
use crate::run::RunResult;
use etcoop_report::fmt_num;
use serde::Serialize;

/// Verdict of a claim whose conditions all hold.
pub const HOLDS: &str = "holds";
/// Verdict of a claim with a failed condition.
pub const DOES_NOT_HOLD: &str = "does not hold";
/// Verdict of a claim that needs a run that is unavailable (did not load or start) or a
/// quantity the run does not have.
pub const UNDECIDED: &str = "undecided";

/// One claim, checked.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Claim {
    /// Short id (tests refer to it).
    pub id: String,
    /// Where it comes from: `paper` (a claim of the paper), `issue N` (a check of this
    /// reproduction).
    pub source: String,
    /// The claim as stated.
    pub claim: String,
    /// What we measured.
    pub measured: String,
    /// [`HOLDS`], [`DOES_NOT_HOLD`] or [`UNDECIDED`].
    pub verdict: String,
}

impl Claim {
    /// A checked claim.
    pub fn new(id: &str, source: &str, claim: &str, measured: String, verdict: String) -> Self {
        Claim {
            id: id.into(),
            source: source.into(),
            claim: claim.into(),
            measured,
            verdict,
        }
    }
}

/// [`HOLDS`] or [`DOES_NOT_HOLD`].
pub fn verdict(b: bool) -> String {
    if b { HOLDS } else { DOES_NOT_HOLD }.into()
}

/// A number measured on one run: `get(run)` in SI units, shown as `scale × value` in `unit`
/// with `digits` significant digits.
#[derive(Clone, Copy, Debug)]
pub struct Quantity {
    /// Name in the "measured" text (e.g. `max |e_px| after 2 s`).
    pub name: &'static str,
    /// Display unit (after `scale`).
    pub unit: &'static str,
    /// Display scale (1e3: m → mm).
    pub scale: f64,
    /// Significant digits shown.
    pub digits: usize,
    /// The value, `None` when the run does not have it.
    pub get: fn(&RunResult) -> Option<f64>,
}

impl Quantity {
    fn show(&self, v: f64) -> String {
        let n = fmt_num(v * self.scale, self.digits);
        if self.unit.is_empty() {
            n
        } else {
            format!("{n} {}", self.unit)
        }
    }
}

/// The comparison of a condition.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cmp {
    /// value ≤ bound.
    AtMost,
    /// value ≥ bound.
    AtLeast,
}

impl Cmp {
    fn holds(self, v: f64, bound: f64) -> bool {
        match self {
            Cmp::AtMost => v <= bound,
            Cmp::AtLeast => v >= bound,
        }
    }
    fn sign(self) -> &'static str {
        match self {
            Cmp::AtMost => "≤",
            Cmp::AtLeast => "≥",
        }
    }
}

/// One condition of a [`Check`].
#[derive(Clone, Debug)]
pub enum Cond {
    /// `quantity(run) cmp bound` (bound in the quantity's SI unit).
    Value {
        /// Run name.
        run: String,
        /// What is measured.
        quantity: Quantity,
        /// How it is compared.
        cmp: Cmp,
        /// The fixed bound.
        bound: f64,
    },
    /// `quantity(run) / quantity(over) cmp bound`.
    Ratio {
        /// Numerator run.
        run: String,
        /// Denominator run.
        over: String,
        /// What is measured.
        quantity: Quantity,
        /// How it is compared.
        cmp: Cmp,
        /// The fixed bound on the ratio.
        bound: f64,
    },
}

impl Cond {
    /// `quantity(run) ≤ bound`.
    pub fn at_most(run: &str, quantity: Quantity, bound: f64) -> Self {
        Cond::Value {
            run: run.into(),
            quantity,
            cmp: Cmp::AtMost,
            bound,
        }
    }
    /// `quantity(run) ≥ bound`.
    pub fn at_least(run: &str, quantity: Quantity, bound: f64) -> Self {
        Cond::Value {
            run: run.into(),
            quantity,
            cmp: Cmp::AtLeast,
            bound,
        }
    }
    /// `quantity(run) / quantity(over) ≥ bound`.
    pub fn ratio_at_least(run: &str, over: &str, quantity: Quantity, bound: f64) -> Self {
        Cond::Ratio {
            run: run.into(),
            over: over.into(),
            quantity,
            cmp: Cmp::AtLeast,
            bound,
        }
    }
}

/// A claim as data: every condition must hold.
#[derive(Clone, Debug)]
pub struct Check {
    /// Short id.
    pub id: String,
    /// Source (`paper`, `issue 9`, …).
    pub source: String,
    /// The claim as stated.
    pub claim: String,
    /// Its conditions (all must hold).
    pub conds: Vec<Cond>,
}

/// The outcome of one condition.
enum Outcome {
    /// Measured, with the text.
    Measured(bool, String),
    /// A run finished early (diverged): the condition fails, with the text.
    Diverged(String),
    /// Not measurable (missing or unavailable run, missing quantity).
    Undecided(String),
}

fn find<'a>(runs: &'a [RunResult], name: &str) -> Result<&'a RunResult, Outcome> {
    let Some(r) = runs.iter().find(|r| r.name == name) else {
        return Err(Outcome::Undecided(format!("{name}: not run")));
    };
    match r.status.as_str() {
        "ok" => Ok(r),
        "diverged" => Err(Outcome::Diverged(format!(
            "{} diverged at t = {} s",
            r.label,
            r.diverged_at_s.map(|t| fmt_num(t, 3)).unwrap_or_default()
        ))),
        _ => Err(Outcome::Undecided(format!(
            "{} unavailable: {}",
            r.label,
            r.message.clone().unwrap_or_default()
        ))),
    }
}

fn value(r: &RunResult, q: &Quantity) -> Result<f64, Outcome> {
    (q.get)(r).ok_or_else(|| Outcome::Undecided(format!("{}: no {}", r.label, q.name)))
}

impl Cond {
    fn evaluate(&self, runs: &[RunResult]) -> Outcome {
        let go = || -> Result<Outcome, Outcome> {
            match self {
                Cond::Value {
                    run,
                    quantity,
                    cmp,
                    bound,
                } => {
                    let r = find(runs, run)?;
                    let v = value(r, quantity)?;
                    let ok = cmp.holds(v, *bound);
                    Ok(Outcome::Measured(
                        ok,
                        format!(
                            "{}: {} = {} ({} {})",
                            r.label,
                            quantity.name,
                            quantity.show(v),
                            cmp.sign(),
                            quantity.show(*bound)
                        ),
                    ))
                }
                Cond::Ratio {
                    run,
                    over,
                    quantity,
                    cmp,
                    bound,
                } => {
                    let (a, b) = (find(runs, run)?, find(runs, over)?);
                    let (va, vb) = (value(a, quantity)?, value(b, quantity)?);
                    let ratio = va / vb;
                    let ok = ratio.is_finite() && cmp.holds(ratio, *bound);
                    Ok(Outcome::Measured(
                        ok,
                        format!(
                            "{} {} vs {} {}: ratio {} ({} {})",
                            a.label,
                            quantity.show(va),
                            b.label,
                            quantity.show(vb),
                            fmt_num(ratio, 3),
                            cmp.sign(),
                            fmt_num(*bound, 3)
                        ),
                    ))
                }
            }
        };
        go().unwrap_or_else(|e| e)
    }
}

impl Check {
    /// A check of `conds`.
    pub fn new(id: &str, source: &str, claim: &str, conds: Vec<Cond>) -> Self {
        Check {
            id: id.into(),
            source: source.into(),
            claim: claim.into(),
            conds,
        }
    }

    /// Evaluate on the runs' results: [`HOLDS`] when every condition holds, [`DOES_NOT_HOLD`]
    /// when one fails (a diverged run fails its conditions), otherwise [`UNDECIDED`] (a run or a
    /// quantity is missing). No condition: undecided.
    pub fn evaluate(&self, runs: &[RunResult]) -> Claim {
        let mut texts = Vec::new();
        let (mut fail, mut undecided) = (false, self.conds.is_empty());
        for c in &self.conds {
            match c.evaluate(runs) {
                Outcome::Measured(ok, t) => {
                    fail |= !ok;
                    texts.push(t);
                }
                Outcome::Diverged(t) => {
                    fail = true;
                    texts.push(t);
                }
                Outcome::Undecided(t) => {
                    undecided = true;
                    texts.push(t);
                }
            }
        }
        let v = if fail {
            DOES_NOT_HOLD
        } else if undecided {
            UNDECIDED
        } else {
            HOLDS
        };
        Claim::new(
            &self.id,
            &self.source,
            &self.claim,
            texts.join("; "),
            v.into(),
        )
    }
}

/// Evaluate every check, in order.
pub fn evaluate_all(checks: &[Check], runs: &[RunResult]) -> Vec<Claim> {
    checks.iter().map(|c| c.evaluate(runs)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::result;

    const N: Quantity = Quantity {
        name: "N",
        unit: "",
        scale: 1.0,
        digits: 4,
        get: |r| r.metrics.as_ref().map(|m| m.transmissions as f64),
    };
    const SAVING: Quantity = Quantity {
        name: "saving",
        unit: "%",
        scale: 100.0,
        digits: 3,
        get: |r| r.metrics.as_ref().map(|m| m.bandwidth_saving),
    };

    #[test]
    fn a_threshold_claim_follows_the_numbers() {
        let check = Check::new(
            "saving",
            "issue 9",
            "saving ≥ 80 %",
            vec![Cond::at_least("a", SAVING, 0.8)],
        );
        let low = [result("a", "ok", 57, 126)];
        let c = check.evaluate(&low);
        assert_eq!(c.verdict, DOES_NOT_HOLD);
        assert_eq!(c.measured, "a: saving = 54.8 % (≥ 80.0 %)");
        // The same check on a better run flips: nothing in the claim is fixed but the bound.
        let high = [result("a", "ok", 20, 126)];
        assert_eq!(check.evaluate(&high).verdict, HOLDS);
        // Exactly at the bound holds (≥).
        let at = [result("a", "ok", 25, 125)];
        assert_eq!(check.evaluate(&at).verdict, HOLDS);
    }

    #[test]
    fn all_conditions_must_hold() {
        let runs = [result("a", "ok", 10, 100), result("b", "ok", 50, 100)];
        let both = Check::new(
            "n",
            "x",
            "both below 20",
            vec![Cond::at_most("a", N, 20.0), Cond::at_most("b", N, 20.0)],
        );
        let c = both.evaluate(&runs);
        assert_eq!(c.verdict, DOES_NOT_HOLD);
        assert_eq!(c.measured, "a: N = 10.00 (≤ 20.00); b: N = 50.00 (≤ 20.00)");
        let ratio = Check::new(
            "r",
            "x",
            "b sends at least 4× a",
            vec![Cond::ratio_at_least("b", "a", N, 4.0)],
        );
        let c = ratio.evaluate(&runs);
        assert_eq!(c.verdict, HOLDS, "{}", c.measured);
        assert_eq!(c.measured, "b 50.00 vs a 10.00: ratio 5.00 (≥ 4.00)");
    }

    #[test]
    fn missing_and_diverged_runs() {
        let check = Check::new("n", "x", "a ≤ 20", vec![Cond::at_most("a", N, 20.0)]);
        // A missing run, an unavailable run: undecided.
        assert_eq!(check.evaluate(&[]).verdict, UNDECIDED);
        let un = [result("a", "unavailable", 0, 0)];
        assert_eq!(check.evaluate(&un).verdict, UNDECIDED);
        // A diverged run fails, even if its partial N is small.
        let div = [result("a", "diverged", 1, 126)];
        let c = check.evaluate(&div);
        assert_eq!(c.verdict, DOES_NOT_HOLD);
        assert!(
            c.measured.contains("diverged at t = 1.50 s"),
            "{}",
            c.measured
        );
        // A failed condition wins over an undecided one.
        let two = Check::new(
            "n",
            "x",
            "",
            vec![Cond::at_most("missing", N, 1.0), Cond::at_most("b", N, 1.0)],
        );
        assert_eq!(
            two.evaluate(&[result("b", "ok", 5, 10)]).verdict,
            DOES_NOT_HOLD
        );
        // No condition: nothing to decide.
        assert_eq!(
            Check::new("e", "x", "", vec![]).evaluate(&[]).verdict,
            UNDECIDED
        );
    }
}
