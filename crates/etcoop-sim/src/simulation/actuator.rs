//! The actuator latch: holds the newest delivered torque command (zero-order hold).
//!
//! A frame is applied when its sequence number is newer than the held one and its payload is
//! known; otherwise it is dropped and counted as stale (reordered, duplicate, or older than the
//! command pool's capacity).

/// The actuator's held command and its counters.
#[derive(Clone, Debug)]
pub struct Actuator {
    tau: Vec<f64>,
    seq: Option<u64>,
    /// Frames applied.
    pub applied: u64,
    /// Frames dropped as stale or duplicate.
    pub stale: u64,
}

impl Actuator {
    /// Holding zero torque on `nj` joints, no frame yet.
    pub fn new(nj: usize) -> Self {
        Actuator {
            tau: vec![0.0; nj],
            seq: None,
            applied: 0,
            stale: 0,
        }
    }

    /// Offer the frame `seq` with its payload (`None`: the payload is no longer available).
    /// Returns whether the held command changed hands (the frame was applied).
    pub fn offer(&mut self, seq: u64, payload: Option<&[f64]>) -> bool {
        let newer = self.seq.is_none_or(|h| seq > h);
        match payload {
            Some(p) if newer => {
                self.tau.copy_from_slice(p);
                self.seq = Some(seq);
                self.applied += 1;
                true
            }
            _ => {
                self.stale += 1;
                false
            }
        }
    }

    /// The held torque (Σn).
    pub fn tau(&self) -> &[f64] {
        &self.tau
    }

    /// Sequence number of the held frame (`None` before the first).
    pub fn seq(&self) -> Option<u64> {
        self.seq
    }
}
