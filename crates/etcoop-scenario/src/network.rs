//! The `[network]` section: which channel carries the controller→actuator frames
//! (controller = node 0, actuator = node 1; theory.md §10). Format: docs/network.md.
//!
//! ```toml
//! [network]
//! kind = "wlan"              # ideal | delay | bernoulli | gilbert-elliott | wlan
//! loss_prob = 0.0            # any WlanParams field (TrueTime defaults when omitted)
//! controller_pos = [0.0, 0.0]
//! actuator_pos = [5.0, 0.0]
//!
//! [[network.interferers]]    # TrueTime interference node (node 2, 3, … in list order)
//! position = [2.5, 2.0]
//! bw_share = 0.2             # probability of one frame per period
//! period = 1e-3              # s
//! bits = 80                  # payload per frame
//! ```
use crate::decode::{self, FieldError, Kinds};
use etcoop_net::{
    BernoulliChannel, BernoulliParams, Channel, DelayChannel, DelayParams, GilbertElliottChannel,
    GilbertElliottParams, IdealChannel, InterfererParams, NetError, NodePos, Wlan, WlanParams,
};
use serde::Deserialize;

/// Channel models.
#[derive(Clone, Debug, Deserialize, PartialEq, Default)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum NetworkSpec {
    /// Zero delay, no loss.
    #[default]
    Ideal,
    /// Constant delay plus optional jitter, lossless.
    Delay(DelayParams),
    /// Independent loss with probability `loss_prob`, constant `delay`.
    Bernoulli(BernoulliParams),
    /// Two-state burst loss.
    GilbertElliott(GilbertElliottParams),
    /// TrueTime's 802.11b CSMA/CA medium with optional interference nodes.
    Wlan(WlanSpec),
}

/// The `wlan` kind: [`WlanParams`] (flattened, TrueTime defaults) plus node positions and
/// interference nodes.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(try_from = "toml::Table")]
pub struct WlanSpec {
    /// MAC/PHY parameters.
    pub params: WlanParams,
    /// Position of the controller (node 0), m. Default (0, 0).
    pub controller_pos: [f64; 2],
    /// Position of the actuator (node 1), m. Default (5, 0).
    pub actuator_pos: [f64; 2],
    /// Interference nodes (nodes 2, 3, … in list order).
    pub interferers: Vec<InterfererSpec>,
}

impl Default for WlanSpec {
    fn default() -> Self {
        Self {
            params: WlanParams::default(),
            controller_pos: [0.0, 0.0],
            actuator_pos: [5.0, 0.0],
            interferers: Vec::new(),
        }
    }
}

/// One `[[network.interferers]]` entry (TrueTime's interference block).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InterfererSpec {
    /// Position, m (required).
    pub position: [f64; 2],
    /// Period of the send decisions, s. Default 1e-3.
    #[serde(default = "default_period")]
    pub period: f64,
    /// Probability of one frame per period. Default 0.
    #[serde(default)]
    pub bw_share: f64,
    /// Payload of each interference frame, bit. Default 80.
    #[serde(default = "default_bits")]
    pub bits: u32,
    /// Time of the first send decision, s. Default 0.
    #[serde(default)]
    pub offset: f64,
    /// Destination: `"broadcast"` (default, never retried), `"controller"` or `"actuator"`.
    #[serde(default)]
    pub dst: InterfererDst,
}

/// Destination of the interference frames.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum InterfererDst {
    /// Broadcast (not acknowledged, not retried).
    #[default]
    Broadcast,
    /// Unicast to the controller node (acknowledged, retried).
    Controller,
    /// Unicast to the actuator node.
    Actuator,
}

fn default_period() -> f64 {
    1e-3
}
fn default_bits() -> u32 {
    80
}

impl TryFrom<toml::Table> for WlanSpec {
    type Error = String;
    fn try_from(t: toml::Table) -> Result<Self, String> {
        WlanSpec::from_table(t, "").map_err(
            |(f, m)| {
                if f.is_empty() {
                    m
                } else {
                    format!("{f}: {m}")
                }
            },
        )
    }
}

impl WlanSpec {
    /// Decode the `wlan` parameters (the table without `kind`); errors name `path` + the field,
    /// e.g. `network.interferers[0].bits`.
    pub fn from_table(mut t: toml::Table, path: &str) -> Result<Self, FieldError> {
        let d = WlanSpec::default();
        let mut take_pos = |key: &str, default: [f64; 2]| match t.remove(key) {
            None => Ok(default),
            Some(v) => decode::at::<[f64; 2]>(v, &decode::join(path, key)),
        };
        let controller_pos = take_pos("controller_pos", d.controller_pos)?;
        let actuator_pos = take_pos("actuator_pos", d.actuator_pos)?;
        let interferers = match t.remove("interferers") {
            None => Vec::new(),
            Some(v) => decode::at::<Vec<InterfererSpec>>(v, &decode::join(path, "interferers"))?,
        };
        if interferers.len() > MAX_INTERFERERS {
            return Err((
                decode::join(path, "interferers"),
                format!(
                    "{} interferers exceed the limit of {MAX_INTERFERERS}",
                    interferers.len()
                ),
            ));
        }
        let params: WlanParams = decode::at(toml::Value::Table(t), path)?;
        Ok(WlanSpec {
            params,
            controller_pos,
            actuator_pos,
            interferers,
        })
    }
}

/// Most interference nodes of a `wlan` channel.
pub const MAX_INTERFERERS: usize = 64;

/// `[network]` kinds (one line per [`NetworkSpec`] variant).
pub const KINDS: Kinds = &[
    ("ideal", decode::no_params),
    ("delay", check_delay),
    ("bernoulli", decode::params::<BernoulliParams>),
    ("gilbert-elliott", decode::params::<GilbertElliottParams>),
    ("wlan", check_wlan),
];

fn check_delay(v: toml::Value, path: &str) -> Result<(), FieldError> {
    if let Some(j) = v.get("jitter") {
        decode::tagged(j, &decode::join(path, "jitter"), JITTER_KINDS)?;
    }
    decode::params::<DelayParams>(v, path)
}

fn check_wlan(v: toml::Value, path: &str) -> Result<(), FieldError> {
    match v {
        toml::Value::Table(t) => WlanSpec::from_table(t, path).map(|_| ()),
        other => Err((
            path.to_string(),
            format!("expected a table, got {}", other.type_str()),
        )),
    }
}

fn net_error(e: NetError) -> String {
    // The models name fields `wlan.x`, `bernoulli.x`, …: report them under `network.`.
    let s = e.to_string();
    for p in ["wlan.", "delay.", "bernoulli.", "gilbert_elliott."] {
        if let Some(rest) = s.strip_prefix(p) {
            return format!("network.{rest}");
        }
    }
    format!("network: {s}")
}

fn check_pos(name: &str, p: [f64; 2]) -> Result<(), (String, String)> {
    if p.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err((
            format!("network.{name}"),
            format!("must be finite, got [{}, {}]", p[0], p[1]),
        ))
    }
}

impl WlanSpec {
    /// Check positions and interferers; `(field path, message)` on error.
    pub fn validate(&self) -> Result<(), (String, String)> {
        check_pos("controller_pos", self.controller_pos)?;
        check_pos("actuator_pos", self.actuator_pos)?;
        for (i, s) in self.interferers.iter().enumerate() {
            let f = |n: &str| format!("network.interferers[{i}].{n}");
            check_pos(&format!("interferers[{i}].position"), s.position)?;
            crate::check::probability(f("bw_share"), s.bw_share)?;
            crate::check::positive(f("period"), s.period)?;
            crate::check::non_negative(f("offset"), s.offset)?;
        }
        Ok(())
    }

    /// The 802.11b model: node 0 controller, node 1 actuator, node `2 + m` interferer `m`.
    pub fn build(&self, seed: u64) -> Result<Wlan, String> {
        self.validate().map_err(|(f, m)| format!("{f}: {m}"))?;
        let mut nodes = vec![NodePos::new(self.controller_pos[0], self.controller_pos[1])];
        nodes.push(NodePos::new(self.actuator_pos[0], self.actuator_pos[1]));
        nodes.extend(
            self.interferers
                .iter()
                .map(|s| NodePos::new(s.position[0], s.position[1])),
        );
        let mut w = Wlan::new(self.params, nodes, seed).map_err(net_error)?;
        for (m, s) in self.interferers.iter().enumerate() {
            w.add_interferer(InterfererParams {
                node: 2 + m,
                period: s.period,
                bw_share: s.bw_share,
                bits: s.bits,
                dst: match s.dst {
                    InterfererDst::Broadcast => None,
                    InterfererDst::Controller => Some(0),
                    InterfererDst::Actuator => Some(1),
                },
                offset: s.offset,
            })
            .map_err(net_error)?;
        }
        Ok(w)
    }
}

impl NetworkSpec {
    /// Validate every parameter; `(field path, message)` on error, e.g.
    /// `("network.interferers[0].bw_share", "must be a probability in [0, 1], got 1.5")`.
    pub fn validate(&self) -> Result<(), (String, String)> {
        match self.build(0) {
            Ok(_) => Ok(()),
            Err(s) => Err(match s.split_once(": ") {
                Some((f, m)) if f.starts_with("network") => (f.to_string(), m.to_string()),
                _ => ("network".to_string(), s),
            }),
        }
    }

    /// Build the channel with the run's seed. Errors name the field (`network.loss_prob: …`).
    pub fn build(&self, seed: u64) -> Result<Box<dyn Channel>, String> {
        Ok(match self {
            NetworkSpec::Ideal => Box::new(IdealChannel::new()),
            NetworkSpec::Delay(p) => Box::new(DelayChannel::new(*p, seed).map_err(net_error)?),
            NetworkSpec::Bernoulli(p) => {
                Box::new(BernoulliChannel::new(*p, seed).map_err(net_error)?)
            }
            NetworkSpec::GilbertElliott(p) => {
                Box::new(GilbertElliottChannel::new(*p, seed).map_err(net_error)?)
            }
            NetworkSpec::Wlan(w) => Box::new(w.build(seed)?),
        })
    }
}

/// `network.jitter` kinds ([`etcoop_net::Jitter`]).
pub const JITTER_KINDS: Kinds = &[
    ("none", decode::no_params),
    ("uniform", decode::params::<jitter_shadow::Uniform>),
    ("exponential", decode::params::<jitter_shadow::Exponential>),
];

/// Field-for-field images of the jitter variants, used only to check their fields with paths.
#[allow(dead_code)]
mod jitter_shadow {
    use serde::Deserialize;

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Uniform {
        max: f64,
    }
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Exponential {
        mean: f64,
    }
}
