//! The runs of the comparison: the main runs (with traces, the paper's cases and the network and
//! adaptation checks) and the case table.
pub use crate::run::{iav_sum, iav_sum_after, RunResult};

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
