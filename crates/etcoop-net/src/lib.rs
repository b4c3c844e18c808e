//! `etcoop-net`: a deterministic discrete-event network simulator of TrueTime's class for the
//! closed-loop simulation of networked event-triggered control (theory.md §10).
//!
//! Every model implements [`Channel`]: the closed loop submits frames with
//! [`Channel::send`] and pulls deliveries with [`Channel::advance_until`], in nondecreasing
//! delivery time (ties: event insertion order). All randomness comes from the crate's seeded
//! [`Rng`] (xoshiro256++), so a run is a pure function of its parameters, seed and inputs.
//!
//! | model | file | parameters |
//! |---|---|---|
//! | [`IdealChannel`] | `ideal.rs` | header bits |
//! | [`DelayChannel`] | `delay.rs` | [`DelayParams`] |
//! | [`BernoulliChannel`] | `bernoulli.rs` | [`BernoulliParams`] |
//! | [`GilbertElliottChannel`] | `gilbert_elliott.rs` | [`GilbertElliottParams`] |
//! | [`Wlan`] (802.11b CSMA/CA) | `wlan.rs` | [`WlanParams`], [`NodePos`], [`InterfererParams`] |
//!
//! Support: [`rng`] (generator), [`queue`] (event heap), [`phy`] (path loss, erfc, BPSK BER),
//! [`error`] (typed construction errors).
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod bernoulli;
pub mod channel;
pub mod delay;
pub mod error;
pub mod gilbert_elliott;
pub mod ideal;
pub mod phy;
pub mod queue;
pub mod rng;
pub mod wlan;

pub use bernoulli::{BernoulliChannel, BernoulliParams};
pub use channel::{Channel, DelaySummary, Delivery, Frame, NetStats, NodeId};
pub use delay::{DelayChannel, DelayParams, Jitter};
pub use error::NetError;
pub use gilbert_elliott::{GilbertElliottChannel, GilbertElliottParams};
pub use ideal::IdealChannel;
pub use queue::EventQueue;
pub use rng::Rng;
pub use wlan::{InterfererParams, NodePos, Wlan, WlanParams};
