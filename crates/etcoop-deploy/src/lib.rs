//! # etcoop-deploy
//!
//! A real deployment of the networked loop: the plant (with its actuator and sensor node) and
//! the controller (with the event-triggering rule) as two programs exchanging sensor and torque
//! frames over UDP. The plant side reuses the steppable loop (`etcoop_sim::Simulation`) with a
//! [`plant::RemotePort`] as its `ControllerPort`; the controller side reuses
//! `etcoop_sim::simulation::ControllerSide`. There is no second loop.
//!
//! - [`handshake`]: the key agreement, Noise `NNpsk0` over the pre-shared key (crate `snow`);
//! - [`frame`]: the versioned header and the XChaCha20-Poly1305 seal under the session keys;
//! - [`message`]: the payloads;
//! - [`replay`]: the anti-replay window;
//! - [`key`]: the pre-shared key file (the handshake's PSK);
//! - [`impair`]: seeded sending-side fault injection;
//! - [`endpoint`]: socket, session, counters;
//! - [`plant`]: `etcoop serve-plant`; [`mod@control`]: `etcoop control`.
//!
//! Two modes: **lockstep** (the plant advances a sample only after the controller's answer,
//! a torque frame or an authenticated hold: the trace equals `etcoop run` byte for byte) and
//! **real time** (wall-clock pacing at the control period; a torque frame takes effect at its
//! measured arrival). Format, protocol and threat model: docs/deploy.md.
#![warn(missing_docs)]

pub mod control;
pub mod endpoint;
pub mod error;
pub mod frame;
pub mod fuzzing;
pub mod handshake;
pub mod impair;
pub mod key;
pub mod message;
pub mod plant;
pub mod replay;
pub mod stats;

pub use control::{control, ControlOptions, ControlOutcome, ControlRun};
pub use error::DeployError;
pub use handshake::KeyLog;
pub use impair::Impairment;
pub use key::{read_key_file, write_key_file, Key};
pub use message::Mode;
pub use plant::{serve_plant, Outcome, PlantOptions, PlantRun, Served};

use etcoop_scenario::Compiled;
use message::Dims;

/// FNV-1a (64 bit) of the scenario as compiled (its spec after overrides, `Debug` form): both
/// programs must load the same scenario.
pub fn fingerprint(c: &Compiled) -> u64 {
    format!("{:?}", c.spec)
        .bytes()
        .fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
        })
}

/// Joints and wrench components of a scenario's frames (planar or spatial).
pub fn dims(c: &Compiled) -> Dims {
    let p = c.plant_kind();
    Dims {
        nj: p.nj(),
        k3: p.wrench_len(),
        spatial: p.spatial().is_some(),
    }
}

/// Refuse scenarios whose sensor frame would not fit a datagram.
fn check_dims(d: Dims) -> Result<(), DeployError> {
    let sensor = 8 + 8 * 4 + 8 * (3 * d.nj + 6 + d.k3 + 13);
    if sensor > frame::MAX_PAYLOAD || d.nj > u16::MAX as usize || d.k3 > u16::MAX as usize {
        return Err(DeployError::Config(format!(
            "the scenario's sensor frame ({sensor} bytes for {} joints, {} wrench components) exceeds the {}-byte payload limit",
            d.nj,
            d.k3,
            frame::MAX_PAYLOAD
        )));
    }
    Ok(())
}

/// Seed stream of each side's impairer.
const PLANT_STREAM: u64 = 0x706c_616e;
const CONTROLLER_STREAM: u64 = 0x6374_726c;
