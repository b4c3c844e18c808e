//! Claims: what a study checks, with a verdict computed from its results.
//!
//! A [`Claim`] is the checked outcome (id, source, statement, what was measured, verdict). A
//! [`Check`] is a claim *as data*: its id, its [`Source`] (a claim of the paper or a target of
//! this software), its statement and its [`Test`]. Every study lists its checks in one table
//! and evaluates them with [`evaluate_all`], so a verdict follows the numbers (it flips when a
//! controller improves) and never is written by hand. A test is a conjunction ([`Test::All`])
//! or a disjunction ([`Test::Any`]) of [`Cond`]s, each a [`Quantity`] of one run (or the ratio
//! of that quantity between two runs) against a fixed bound, or, for what is measured on a
//! study's sweeps rather than on one run, a function of the study's output ([`Test::Measure`]).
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
    /// Where it comes from: `paper` (a claim of the paper) or `target` (a target this software
    /// sets itself), see [`Source`].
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

/// Where a claim comes from (the claims table's source column).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// A claim of the paper, re-checked on our runs.
    Paper,
    /// A target this software holds itself to (accuracy, bandwidth, robustness).
    Target,
}

impl Source {
    /// `paper` or `target`.
    pub fn as_str(self) -> &'static str {
        match self {
            Source::Paper => "paper",
            Source::Target => "target",
        }
    }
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
    /// Significant digits shown; 0: a whole number (counts).
    pub digits: usize,
    /// The value, `None` when the run does not have it.
    pub get: fn(&RunResult) -> Option<f64>,
}

impl Quantity {
    fn show(&self, v: f64) -> String {
        let n = if self.digits == 0 {
            format!("{:.0}", v * self.scale)
        } else {
            fmt_num(v * self.scale, self.digits)
        };
        if self.unit.is_empty() {
            n
        } else {
            format!("{n} {}", self.unit)
        }
    }
}

/// A quantity shown scaled by `scale` with 3 significant digits.
const fn quantity(
    name: &'static str,
    unit: &'static str,
    scale: f64,
    get: fn(&RunResult) -> Option<f64>,
) -> Quantity {
    Quantity {
        name,
        unit,
        scale,
        digits: 3,
        get,
    }
}

/// `max |e_k| after 2 s` of coordinate `k` (0 p_x, 1 p_z in mm; 2 φ, 3 ϱ in mrad) read by `get`
/// (the planar metrics or the 3-D quantities).
pub const fn max_error(k: usize, get: fn(&RunResult) -> Option<f64>) -> Quantity {
    let (name, unit) = match k {
        0 => ("max |e_px| after 2 s", "mm"),
        1 => ("max |e_pz| after 2 s", "mm"),
        2 => ("max |e_φ| after 2 s", "mrad"),
        _ => ("max |e_ϱ| after 2 s", "mrad"),
    };
    quantity(name, unit, 1e3, get)
}

/// The IAV over the whole run of coordinate `k` (0 p_x, 1 p_z in mm·s; 2 φ in mrad·s) read by
/// `get`.
pub const fn iav_error(k: usize, get: fn(&RunResult) -> Option<f64>) -> Quantity {
    let (name, unit) = match k {
        0 => ("IAV e_px", "mm·s"),
        1 => ("IAV e_pz", "mm·s"),
        _ => ("IAV e_φ", "mrad·s"),
    };
    quantity(name, unit, 1e3, get)
}

/// RMS of the internal force after 2 s, N, read by `get`.
pub const fn internal_force_rms(get: fn(&RunResult) -> Option<f64>) -> Quantity {
    quantity("internal-force RMS after 2 s", "N", 1.0, get)
}

/// Bandwidth saving against time-triggered sending, from the run's metrics.
pub const SAVING: Quantity = Quantity {
    name: "saving vs TT",
    unit: "%",
    scale: 100.0,
    digits: 3,
    get: |r| r.metrics.as_ref().map(|m| m.bandwidth_saving),
};

/// Mean inter-event time, s.
pub const MEAN_IET: Quantity = Quantity {
    name: "mean inter-event time",
    unit: "s",
    scale: 1.0,
    digits: 3,
    get: |r| r.metrics.as_ref().map(|m| m.inter_event.mean_s),
};

/// Transmissions N.
pub const TRANSMISSIONS: Quantity = Quantity {
    name: "N",
    unit: "",
    scale: 1.0,
    digits: 0,
    get: |r| r.metrics.as_ref().map(|m| m.transmissions as f64),
};

/// Torque-increment sign changes per joint per second (chattering).
pub const SIGN_CHANGES: Quantity = Quantity {
    name: "torque sign changes",
    unit: "/s",
    scale: 1.0,
    digits: 3,
    get: |r| r.metrics.as_ref().map(|m| m.torque_sign_change_rate),
};

/// The comparison of a condition.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cmp {
    /// value ≤ bound.
    AtMost,
    /// value ≥ bound.
    AtLeast,
    /// value < bound.
    Below,
    /// value > bound.
    Above,
}

impl Cmp {
    fn holds(self, v: f64, bound: f64) -> bool {
        match self {
            Cmp::AtMost => v <= bound,
            Cmp::AtLeast => v >= bound,
            Cmp::Below => v < bound,
            Cmp::Above => v > bound,
        }
    }
    fn sign(self) -> &'static str {
        match self {
            Cmp::AtMost => "≤",
            Cmp::AtLeast => "≥",
            Cmp::Below => "<",
            Cmp::Above => ">",
        }
    }
}

/// One condition of a [`Test`].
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
    /// `quantity(run) cmp bound`.
    pub fn value(run: &str, quantity: Quantity, cmp: Cmp, bound: f64) -> Self {
        Cond::Value {
            run: run.into(),
            quantity,
            cmp,
            bound,
        }
    }
    /// `quantity(run) ≤ bound`.
    pub fn at_most(run: &str, quantity: Quantity, bound: f64) -> Self {
        Cond::value(run, quantity, Cmp::AtMost, bound)
    }
    /// `quantity(run) ≥ bound`.
    pub fn at_least(run: &str, quantity: Quantity, bound: f64) -> Self {
        Cond::value(run, quantity, Cmp::AtLeast, bound)
    }
    /// `quantity(run) / quantity(over) cmp bound`.
    pub fn ratio(run: &str, over: &str, quantity: Quantity, cmp: Cmp, bound: f64) -> Self {
        Cond::Ratio {
            run: run.into(),
            over: over.into(),
            quantity,
            cmp,
            bound,
        }
    }
    /// `quantity(run) / quantity(over) ≥ bound`.
    pub fn ratio_at_least(run: &str, over: &str, quantity: Quantity, bound: f64) -> Self {
        Cond::ratio(run, over, quantity, Cmp::AtLeast, bound)
    }
    /// The runs the condition reads.
    pub fn runs(&self) -> Vec<&str> {
        match self {
            Cond::Value { run, .. } => vec![run],
            Cond::Ratio { run, over, .. } => vec![run, over],
        }
    }
}

/// What a [`Test::Measure`] found: the text, and whether the claim holds (`None`: undecided).
#[derive(Clone, Debug, PartialEq)]
pub struct Measured {
    /// What was measured.
    pub text: String,
    /// The verdict, `None` when it cannot be decided (a run or a number is missing).
    pub holds: Option<bool>,
}

impl Measured {
    /// A decided measurement.
    pub fn decided(text: impl Into<String>, holds: bool) -> Self {
        Measured {
            text: text.into(),
            holds: Some(holds),
        }
    }
    /// An undecided one.
    pub fn undecided(text: impl Into<String>) -> Self {
        Measured {
            text: text.into(),
            holds: None,
        }
    }
}

/// A measurement of a study's whole output `O` (sweeps, fronts, an identification).
pub type Measure<O> = Box<dyn Fn(&O) -> Measured + Send + Sync>;

/// How a [`Check`] is decided.
pub enum Test<O> {
    /// Every condition holds (no condition: undecided).
    All(Vec<Cond>),
    /// At least one condition holds (no condition: undecided).
    Any(Vec<Cond>),
    /// Measured on the study's output.
    Measure(Measure<O>),
}

/// A claim as data: id, source, statement and how it is decided. `O` is the study output a
/// [`Test::Measure`] reads (`()` for a study whose claims are all conditions on runs).
pub struct Check<O = ()> {
    /// Short id.
    pub id: String,
    /// Where it comes from.
    pub source: Source,
    /// The claim as stated.
    pub claim: String,
    /// How it is decided.
    pub test: Test<O>,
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

/// The verdict and text of a conjunction (`all`) or disjunction of `conds`: a diverged run
/// fails its conditions; a failed condition decides a conjunction, a held one a disjunction;
/// otherwise an undecided condition (or none at all) leaves it undecided.
fn conds_measured(conds: &[Cond], all: bool, runs: &[RunResult]) -> Measured {
    let mut texts = Vec::new();
    let (mut held, mut failed, mut undecided) = (false, false, conds.is_empty());
    for c in conds {
        let t = match c.evaluate(runs) {
            Outcome::Measured(ok, t) => {
                held |= ok;
                failed |= !ok;
                t
            }
            Outcome::Diverged(t) => {
                failed = true;
                t
            }
            Outcome::Undecided(t) => {
                undecided = true;
                t
            }
        };
        texts.push(t);
    }
    let holds = if all {
        if failed {
            Some(false)
        } else if undecided {
            None
        } else {
            Some(true)
        }
    } else if held && !conds.is_empty() {
        Some(true)
    } else if undecided {
        None
    } else {
        Some(false)
    };
    Measured {
        text: texts.join("; "),
        holds,
    }
}

impl<O> Check<O> {
    fn with(id: &str, source: Source, claim: &str, test: Test<O>) -> Self {
        Check {
            id: id.into(),
            source,
            claim: claim.into(),
            test,
        }
    }
    /// A check that holds when every one of `conds` holds.
    pub fn all(id: &str, source: Source, claim: &str, conds: Vec<Cond>) -> Self {
        Check::with(id, source, claim, Test::All(conds))
    }
    /// A check that holds when at least one of `conds` holds.
    pub fn any(id: &str, source: Source, claim: &str, conds: Vec<Cond>) -> Self {
        Check::with(id, source, claim, Test::Any(conds))
    }
    /// A check measured on the study's output by `f`.
    pub fn measure(
        id: &str,
        source: Source,
        claim: &str,
        f: impl Fn(&O) -> Measured + Send + Sync + 'static,
    ) -> Self {
        Check::with(id, source, claim, Test::Measure(Box::new(f)))
    }

    /// The conditions of the check (empty for a measured one).
    pub fn conds(&self) -> &[Cond] {
        match &self.test {
            Test::All(c) | Test::Any(c) => c,
            Test::Measure(_) => &[],
        }
    }

    /// Evaluate on the study's output and its runs' results: [`HOLDS`], [`DOES_NOT_HOLD`] or
    /// [`UNDECIDED`] (a run or a quantity is missing), see [`Test`].
    pub fn evaluate(&self, out: &O, runs: &[RunResult]) -> Claim {
        let m = match &self.test {
            Test::All(c) => conds_measured(c, true, runs),
            Test::Any(c) => conds_measured(c, false, runs),
            Test::Measure(f) => f(out),
        };
        let v = match m.holds {
            Some(true) => HOLDS,
            Some(false) => DOES_NOT_HOLD,
            None => UNDECIDED,
        };
        Claim::new(
            &self.id,
            self.source.as_str(),
            &self.claim,
            m.text,
            v.into(),
        )
    }
}

/// Evaluate every check, in order: the one code path of every study's claims.
pub fn evaluate_all<O>(checks: &[Check<O>], out: &O, runs: &[RunResult]) -> Vec<Claim> {
    checks.iter().map(|c| c.evaluate(out, runs)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::result;

    const N: Quantity = TRANSMISSIONS;
    const SAVING: Quantity = Quantity {
        name: "saving",
        unit: "%",
        scale: 100.0,
        digits: 3,
        get: |r| r.metrics.as_ref().map(|m| m.bandwidth_saving),
    };

    #[test]
    fn a_threshold_claim_follows_the_numbers() {
        let check = Check::all(
            "saving",
            Source::Target,
            "saving ≥ 80 %",
            vec![Cond::at_least("a", SAVING, 0.8)],
        );
        let low = [result("a", "ok", 57, 126)];
        let c = check.evaluate(&(), &low);
        assert_eq!(c.verdict, DOES_NOT_HOLD);
        assert_eq!(c.measured, "a: saving = 54.8 % (≥ 80.0 %)");
        // The same check on a better run flips: nothing in the claim is fixed but the bound.
        let high = [result("a", "ok", 20, 126)];
        assert_eq!(check.evaluate(&(), &high).verdict, HOLDS);
        // Exactly at the bound holds (≥).
        let at = [result("a", "ok", 25, 125)];
        assert_eq!(check.evaluate(&(), &at).verdict, HOLDS);
    }

    #[test]
    fn all_conditions_must_hold() {
        let runs = [result("a", "ok", 10, 100), result("b", "ok", 50, 100)];
        let both = Check::all(
            "n",
            Source::Target,
            "both below 20",
            vec![Cond::at_most("a", N, 20.0), Cond::at_most("b", N, 20.0)],
        );
        let c = both.evaluate(&(), &runs);
        assert_eq!(c.verdict, DOES_NOT_HOLD);
        assert_eq!(c.measured, "a: N = 10 (≤ 20); b: N = 50 (≤ 20)");
        let ratio = Check::all(
            "r",
            Source::Target,
            "b sends at least 4× a",
            vec![Cond::ratio_at_least("b", "a", N, 4.0)],
        );
        let c = ratio.evaluate(&(), &runs);
        assert_eq!(c.verdict, HOLDS, "{}", c.measured);
        assert_eq!(c.measured, "b 50 vs a 10: ratio 5.00 (≥ 4.00)");
    }

    #[test]
    fn missing_and_diverged_runs() {
        let check = Check::all(
            "n",
            Source::Target,
            "a ≤ 20",
            vec![Cond::at_most("a", N, 20.0)],
        );
        // A missing run, an unavailable run: undecided.
        assert_eq!(check.evaluate(&(), &[]).verdict, UNDECIDED);
        let un = [result("a", "unavailable", 0, 0)];
        assert_eq!(check.evaluate(&(), &un).verdict, UNDECIDED);
        // A diverged run fails, even if its partial N is small.
        let div = [result("a", "diverged", 1, 126)];
        let c = check.evaluate(&(), &div);
        assert_eq!(c.verdict, DOES_NOT_HOLD);
        assert!(
            c.measured.contains("diverged at t = 1.50 s"),
            "{}",
            c.measured
        );
        // A failed condition wins over an undecided one.
        let two = Check::all(
            "n",
            Source::Target,
            "",
            vec![Cond::at_most("missing", N, 1.0), Cond::at_most("b", N, 1.0)],
        );
        assert_eq!(
            two.evaluate(&(), &[result("b", "ok", 5, 10)]).verdict,
            DOES_NOT_HOLD
        );
        // No condition: nothing to decide.
        assert_eq!(
            Check::all("e", Source::Target, "", vec![])
                .evaluate(&(), &[])
                .verdict,
            UNDECIDED
        );
    }

    #[test]
    fn any_condition_and_strict_bounds() {
        let runs = [result("a", "ok", 10, 100), result("b", "ok", 50, 100)];
        // Strict: 10 < 10 fails, 10 > 9 holds.
        let below = Check::all(
            "s",
            Source::Paper,
            "",
            vec![Cond::value("a", N, Cmp::Below, 10.0)],
        );
        let c = below.evaluate(&(), &runs);
        assert_eq!(c.verdict, DOES_NOT_HOLD);
        assert_eq!(c.measured, "a: N = 10 (< 10)");
        assert_eq!(c.source, "paper");
        let above = Check::all(
            "s",
            Source::Paper,
            "",
            vec![Cond::ratio("b", "a", N, Cmp::Above, 4.9)],
        );
        assert_eq!(above.evaluate(&(), &runs).verdict, HOLDS);
        // Any: one held condition is enough; none held fails; none decided is undecided.
        let any = |conds| Check::any("y", Source::Target, "", conds);
        let one = any(vec![
            Cond::at_most("a", N, 1.0),
            Cond::at_least("b", N, 50.0),
        ]);
        assert_eq!(one.evaluate(&(), &runs).verdict, HOLDS);
        let none = any(vec![Cond::at_most("a", N, 1.0), Cond::at_most("b", N, 1.0)]);
        assert_eq!(none.evaluate(&(), &runs).verdict, DOES_NOT_HOLD);
        let missing = any(vec![
            Cond::at_most("a", N, 1.0),
            Cond::at_most("gone", N, 1.0),
        ]);
        assert_eq!(missing.evaluate(&(), &runs).verdict, UNDECIDED);
        assert_eq!(any(vec![]).evaluate(&(), &runs).verdict, UNDECIDED);
    }

    #[test]
    fn counts_show_as_whole_numbers() {
        let runs = [result("a", "ok", 70, 628), result("b", "ok", 1234, 1300)];
        let c = Check::all(
            "n",
            Source::Paper,
            "",
            vec![Cond::ratio("b", "a", TRANSMISSIONS, Cmp::Above, 1.0)],
        )
        .evaluate(&(), &runs);
        assert_eq!(c.measured, "b 1234 vs a 70: ratio 17.6 (> 1.00)");
        assert_eq!(c.verdict, HOLDS);
    }

    #[test]
    fn a_measured_check_reads_the_study_output() {
        let check = Check::measure("m", Source::Paper, "the sweep is stable", |out: &u32| {
            if *out == 0 {
                Measured::undecided("no sweep")
            } else {
                Measured::decided(format!("{out} unstable"), *out < 2)
            }
        });
        let c = check.evaluate(&1, &[]);
        assert_eq!(
            (c.verdict.as_str(), c.measured.as_str()),
            (HOLDS, "1 unstable")
        );
        assert_eq!(check.evaluate(&3, &[]).verdict, DOES_NOT_HOLD);
        assert_eq!(check.evaluate(&0, &[]).verdict, UNDECIDED);
        assert_eq!(check.evaluate(&0, &[]).id, "m");
        assert!(check.conds().is_empty());
    }
}
