//! The scenario path: TOML text + `--set` overrides → spec → `compile` (docs/scenarios.md).
//!
//! Input: UTF-8 (lossy) text; the part before a line `%%` is the scenario file, every line
//! after it one `--set KEY=VALUE`. Oracle: no panic; an error is one line with a message; an
//! accepted scenario satisfies the limits `compile` promises (finite timing within the sample
//! and step limits, a valid name, a buildable channel) and its notes are one line each.
use crate::{Outcome, Target};
use etcoop_scenario::validate::{MAX_NAME_BYTES, MAX_PLANT_STEPS, MAX_SAMPLES};

/// The target.
pub const TARGET: Target = Target {
    name: "scenario",
    seeds,
    dictionary: DICTIONARY,
    run,
};

const DICTIONARY: &[&str] = &[
    "\n%%\n",
    "=",
    "\"",
    "[",
    "]",
    "{",
    "}",
    ",",
    ".",
    "\n",
    "#",
    "'''",
    "\"\"\"",
    "[[arms]]\n",
    "[network]\n",
    "[trigger]\n",
    "[controller]\n",
    "[reference]\n",
    "[plant]\n",
    "[sensors]\n",
    "kind = ",
    "kind=\"wlan\"",
    "kind=\"delay\"",
    "kind=\"bernoulli\"",
    "kind=\"gilbert-elliott\"",
    "kind=\"ideal\"",
    "kind=\"tt\"",
    "kind=\"lyapunov\"",
    "kind=\"dynamic\"",
    "kind=\"fixed\"",
    "kind=\"none\"",
    "kind=\"hold\"",
    "kind=\"lemniscate\"",
    "kind=\"et-smc\"",
    "kind=\"et-ac\"",
    "kind=\"ab\"",
    "kind=\"gravity-compensation\"",
    "preset = \"scorbot-planar-3r\"",
    "interferers=[{position=[1.0,1.0],period=1e-7,bw_share=0.5}]",
    "jitter={kind=\"uniform\",max=0.001}",
    "duration=",
    "sample_time=",
    "plant_step=",
    "seed=",
    "gravity=",
    "name=",
    "trigger.xi=",
    "trigger.xi_f=",
    "controller.c3=",
    "controller.delta=",
    "controller.sr_inverse.damping=",
    "controller.kind=",
    "network.loss_prob=",
    "network.kind=",
    "network.interferers.0.bits=",
    "network.interferers.0.period=",
    "reference.amplitude=",
    "reference.rate=",
    "object.initial_pose=",
    "object.initial_velocity=",
    "arms.0.base=",
    "arms.1.links.2.mass=",
    "arms.0.links=",
    "arms.7.base=",
    "plant.min_sigma=",
    "plant.max_joint_speed=",
    "sensors.noise.q=",
    "sensors.link=network",
    "trigger_evaluation=continuous",
    "disturbance.scale=",
    "controller={kind=\"none\"}",
    "trigger={kind=\"tt\"}",
    "network={kind=\"wlan\"}",
    "=[]",
    "=[0.0,0.0]",
    "=[[]]",
    "plant=[0.0,0.0]",
    "plant.rapier=[]",
    "sensors.noise=[0.01]",
    "kernels=[]",
    "kernels.sensor=[]",
    "belief=[1.0]",
    "object=[]",
    "controller.force=[1.0]",
    "controller.adaptation=[]",
    "controller.regressor_terms=[]",
    "controller.sr_inverse=[]",
    "arms.0=[]",
    "arms.0.grasp=[]",
    "arms.0.links.0=[]",
    "network.interferers.0=[]",
    "trigger.kind=tt",
    "trigger.kind=\"fixed\"",
    "trigger.kind=dynamic",
    "trigger.kind=state-error",
    "controller.kind=\"ab\"",
    "controller.kind=et-smc",
    "controller.kind=et-ac",
    "controller.kind=proposed",
    "controller.kind=gravity-compensation",
    "network.kind=\"bernoulli\"",
    "network.kind=wlan",
    "network.jitter.kind=exponential",
    "disturbance.kind=none",
    "disturbance.kind=paper",
    "disturbance.joints=[2, 3, 4]",
    "disturbance.joints=[0, 9, 9]",
    "arms.0.friction=[0.5, 0.5, 0.5, 0.5, 0.5]",
    "arms.1.coulomb=[-1.0]",
    "arms.0.coulomb_velocity=[0.0]",
    "reference.kind=hold",
    "reference.kind=lemniscate",
    "kernels.controller.exec.kind=measured",
    "kernels.sensor.load.0.exec.kind=normal",
    "seed=-1",
    "\r",
    "\u{1}",
    "\u{7f}",
    "true",
    "false",
    "\u{0}",
    "\u{feff}",
    "é",
    "\r\n",
];

fn seeds() -> Vec<Vec<u8>> {
    etcoop_scenario::builtins::BUILTINS
        .iter()
        .map(|b| b.2.as_bytes().to_vec())
        .collect()
}

fn run(input: &[u8]) -> Result<Outcome, String> {
    let text = String::from_utf8_lossy(input);
    let (toml, sets) = match text.split_once("\n%%\n") {
        Some((t, s)) => (t, s.lines().map(str::to_string).collect::<Vec<_>>()),
        None => (text.as_ref(), Vec::new()),
    };
    match etcoop_scenario::load_text("fuzz.toml", toml, &sets) {
        Err(e) => {
            let m = e.to_string();
            if m.contains('\n') {
                return Err(format!("multi-line error: {m:?}"));
            }
            let message = match &e {
                etcoop_scenario::ScenarioError::Parse { message, .. }
                | etcoop_scenario::ScenarioError::Field { message, .. }
                | etcoop_scenario::ScenarioError::Override { message, .. } => message.as_str(),
                etcoop_scenario::ScenarioError::NotFound(_, why) => why.as_str(),
            };
            if message.trim().is_empty() || message.trim().starts_with("(column") {
                return Err(format!("error without a message: {m:?}"));
            }
            Ok(Outcome::Rejected)
        }
        Ok(c) => {
            let r = &c.run;
            let ok = r.duration.is_finite()
                && r.sample_time > 0.0
                && r.sample_time <= r.duration
                && r.plant_step > 0.0
                && r.plant_step <= r.sample_time
                && r.duration / r.sample_time <= MAX_SAMPLES * (1.0 + 1e-9)
                && r.duration / r.plant_step <= MAX_PLANT_STEPS * (1.0 + 1e-9)
                && r.x0.iter().chain(&r.v0).all(|v| v.is_finite());
            if !ok {
                return Err(format!("accepted timing outside the limits: {r:?}"));
            }
            if c.spec.name.is_empty() || c.spec.name.len() > MAX_NAME_BYTES {
                return Err(format!("accepted name {:?}", c.spec.name));
            }
            if let Some(n) = c.notes.iter().find(|n| n.contains('\n') || n.is_empty()) {
                return Err(format!("note not on one line: {n:?}"));
            }
            if let Err(e) = c.spec.network.validate() {
                return Err(format!("accepted a channel that does not build: {e:?}"));
            }
            Ok(Outcome::Accepted)
        }
    }
}
