//! The runs of the comparison: the main runs (with traces, the paper's cases and the checks of
//! issue 7), the case table, and running one scenario variant into a [`RunResult`].
use etcoop_sim::metrics::Metrics;
use etcoop_sim::summary::{Communication, Summary};
use etcoop_sim::trace::Trace;
use serde::Serialize;

/// One run of the comparison: name (directory under `runs/`), label (tables, legends), the
/// built-in that spells it out (if any), overrides applied after the user's.
pub struct RunDef {
    /// Directory name under `runs/`.
    pub name: &'static str,
    /// Display label.
    pub label: &'static str,
    /// Built-in scenario with the same outputs.
    pub builtin: &'static str,
    /// Overrides.
    pub sets: Vec<String>,
}

fn s(v: &str) -> String {
    v.to_string()
}

/// The ET-SMC run's controller and trigger (paper gains; Kumari et al.'s state-error rule).
pub const SMC: &str = r#"controller={kind="et-smc"}"#;
/// The ET-SMC rule with threshold share ρ.
pub fn smc_trigger(rho: f64) -> String {
    format!(r#"trigger={{kind="state-error",rho={rho},beta=0.5,lipschitz=0.5}}"#)
}
/// The ET-AC run's controller.
pub const AC: &str = r#"controller={kind="et-ac"}"#;
/// Xing's switching rule with both thresholds scaled by `scale` (1: δ = 0.1, m1 = 0.5 N·m,
/// m2 = 2 N·m, level D = 20 N·m).
pub fn ac_trigger(scale: f64) -> String {
    format!(
        r#"trigger={{kind="switching",delta=0.1,m1={},m2={},level=20.0}}"#,
        0.5 * scale,
        2.0 * scale
    )
}
/// The 802.11b WLAN of `paper-wlan` (TrueTime defaults, one interference node at BWshare 0.2).
pub const WLAN: &str = r#"network={kind="wlan",loss_prob=0.0,controller_pos=[0.0,0.0],actuator_pos=[5.0,0.0],interferers=[{position=[2.5,2.0],bw_share=0.2,period=1e-3,bits=80}]}"#;
/// Sensor snapshots over the scenario's network too.
pub const NET_SENSORS: &str = r#"sensors.link="network""#;
/// A constant one-way delay of `d` seconds on the network.
pub fn delay(d: f64) -> String {
    format!(r#"network={{kind="delay",delay={d}}}"#)
}

/// The main runs, in table order.
pub fn run_defs() -> Vec<RunDef> {
    let tt = s(r#"trigger={kind="tt"}"#);
    vec![
        RunDef {
            name: "proposed",
            label: "proposed (ET)",
            builtin: "paper",
            sets: vec![],
        },
        RunDef {
            name: "tt-ab",
            label: "TT-AB",
            builtin: "paper-tt-ab",
            sets: vec![s("controller.kind=ab"), tt.clone()],
        },
        RunDef {
            name: "tt-auab",
            label: "TT-AUAB",
            builtin: "paper-tt-auab",
            sets: vec![s("controller.kind=auab"), tt],
        },
        RunDef {
            name: "et-ab",
            label: "ET-AB",
            builtin: "paper-et-ab",
            sets: vec![s("controller.kind=ab")],
        },
        RunDef {
            name: "et-auab",
            label: "ET-AUAB",
            builtin: "paper-et-auab",
            sets: vec![s("controller.kind=auab")],
        },
        RunDef {
            name: "proposed-drop40",
            label: "proposed, drop 0.4",
            builtin: "paper-drop40",
            sets: vec![s(r#"network={kind="bernoulli",loss_prob=0.4}"#)],
        },
        RunDef {
            name: "proposed-wlan",
            label: "proposed, 802.11b WLAN",
            builtin: "paper-wlan",
            sets: vec![s(WLAN)],
        },
        RunDef {
            name: "proposed-wlan-sensors",
            label: "proposed, WLAN, networked sensors",
            builtin: "",
            sets: vec![s(WLAN), s(NET_SENSORS)],
        },
        RunDef {
            name: "proposed-delay10",
            label: "proposed, 10 ms delay both links",
            builtin: "",
            sets: vec![s(NET_SENSORS), delay(0.01)],
        },
        RunDef {
            name: "proposed-frozen",
            label: "proposed, adaptation off",
            builtin: "",
            sets: vec![s("controller.adaptation.gain=0")],
        },
        RunDef {
            name: "et-smc",
            label: "ET-SMC",
            builtin: "paper-et-smc",
            sets: vec![s(SMC), smc_trigger(0.1)],
        },
        RunDef {
            name: "et-ac",
            label: "ET-AC",
            builtin: "paper-et-ac",
            sets: vec![s(AC), ac_trigger(1.0)],
        },
    ]
}

/// The cases: (number, title, run names; the first is the proposed law).
pub const CASES: [(u8, &str, &[&str]); 4] = [
    (
        1,
        "Case 1: proposed ET law vs time-triggered AB and AUAB",
        &["proposed", "tt-ab", "tt-auab"],
    ),
    (
        2,
        "Case 2: the Lyapunov rule on AB and AUAB vs the proposed; packet drop 0.4",
        &["proposed", "et-ab", "et-auab", "proposed-drop40"],
    ),
    (
        3,
        "Case 3: proposed vs ET-SMC and ET-AC",
        &["proposed", "et-smc", "et-ac"],
    ),
    (
        4,
        "Network: the proposed law over TrueTime's 802.11b WLAN (interference BWshare 0.2), with a constant delay, and with its adaptation off",
        &[
            "proposed",
            "proposed-wlan",
            "proposed-wlan-sensors",
            "proposed-delay10",
            "proposed-frozen",
        ],
    ),
];

/// Outcome of one run.
#[derive(Clone, Debug, Serialize)]
pub struct RunResult {
    /// Run name (directory `runs/<name>`).
    pub name: String,
    /// Display label.
    pub label: String,
    /// Built-in scenario that spells out the same run (empty: none).
    pub builtin: String,
    /// Overrides applied after the user's.
    pub sets: Vec<String>,
    /// `ok`, `diverged` or `unavailable` (the scenario did not load or start, see `message`).
    pub status: String,
    /// Divergence reason or load error.
    pub message: Option<String>,
    /// When it diverged, s.
    pub diverged_at_s: Option<f64>,
    /// Controller name.
    pub controller: String,
    /// Communication counters.
    pub communication: Option<Communication>,
    /// Comparison metrics.
    pub metrics: Option<Metrics>,
    /// Run summary (written to `runs/<name>/summary.json`).
    #[serde(skip)]
    pub summary: Option<Summary>,
    /// Trace (written to `runs/<name>/trace.csv`; figures).
    #[serde(skip)]
    pub trace: Option<Trace>,
    /// Λ̂ before each sample's update (the estimates the controller used), when recorded.
    #[serde(skip)]
    pub estimates: Option<Vec<Vec<f64>>>,
}

impl RunResult {
    /// Finished without diverging.
    pub fn ok(&self) -> bool {
        self.status == "ok"
    }
    /// Loaded and started.
    pub fn available(&self) -> bool {
        self.status != "unavailable"
    }
    /// Finished and within `pos` m / `ang` rad after the window.
    pub fn within(&self, pos: f64, ang: f64) -> bool {
        self.ok()
            && self.metrics.as_ref().is_some_and(|m| {
                m.max_error_after_window[0] <= pos
                    && m.max_error_after_window[1] <= pos
                    && m.max_error_after_window[2] <= ang
            })
    }
}

/// What to keep of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Keep {
    /// Summary and metrics only (sweeps).
    Summary,
    /// And the trace.
    Trace,
    /// And the trace and Λ̂ at every sample.
    Estimates,
}

/// Load `base` with the user's `user` overrides and the run's `sets`, run it, and collect the
/// outcome (a run that does not load or start is `unavailable`).
pub fn do_run(
    base: &str,
    user: &[String],
    name: &str,
    label: &str,
    builtin: &str,
    sets: &[String],
    keep: Keep,
) -> RunResult {
    let mut all = user.to_vec();
    all.extend_from_slice(sets);
    let mut r = RunResult {
        name: name.into(),
        label: label.into(),
        builtin: builtin.into(),
        sets: sets.to_vec(),
        status: "unavailable".into(),
        message: None,
        diverged_at_s: None,
        controller: String::new(),
        communication: None,
        metrics: None,
        summary: None,
        trace: None,
        estimates: None,
    };
    let c = match etcoop_scenario::load(base, &all) {
        Ok(c) => c,
        Err(e) => {
            r.message = Some(format!("scenario did not load: {e}"));
            return r;
        }
    };
    let mut sim = match c.simulation() {
        Ok(s) => s,
        Err(e) => {
            r.message = Some(format!("run did not start: {e}"));
            return r;
        }
    };
    if keep == Keep::Estimates {
        let mut est = Vec::new();
        loop {
            if let Some(th) = sim.controller_state_part("lambda_hat") {
                est.push(th.to_vec());
            }
            if sim.step() != etcoop_sim::Status::Running {
                break;
            }
        }
        r.estimates = Some(est);
    } else {
        sim.run();
    }
    let (mut out, comm) = sim.finish();
    c.add_metrics(&mut out, &comm);
    let sm = out.summary;
    r.status = if sm.diverged { "diverged" } else { "ok" }.into();
    r.message = sm.divergence_reason.clone();
    r.diverged_at_s = sm.diverged_at_s;
    r.controller = sm.controller.clone();
    r.communication = sm.communication.clone();
    r.metrics = sm.metrics.clone();
    r.summary = Some(sm);
    if keep != Keep::Summary {
        r.trace = Some(out.trace);
    }
    r
}

/// `IAV_Σ = IAV(e_px) + IAV(e_pz)` [mm·s] `+ IAV(e_φ)` [mrad·s] (the scalar accuracy of the
/// transmission comparison), over the whole run.
pub fn iav_sum(m: &Metrics) -> f64 {
    1e3 * (m.iav_error[0] + m.iav_error[1] + m.iav_error[2])
}

/// The same over the rows after the window (the steady state).
pub fn iav_sum_after(m: &Metrics) -> f64 {
    1e3 * (m.iav_error_after_window[0] + m.iav_error_after_window[1] + m.iav_error_after_window[2])
}
