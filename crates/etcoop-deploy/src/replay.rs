//! The anti-replay window (the sliding bitmap of RFC 4303 §3.4.3 / RFC 6479): the highest
//! sequence number accepted so far, `top`, and one bit for each of the [`WINDOW`] numbers
//! `top, top − 1, …, top − WINDOW + 1` telling whether it was accepted. A number above `top` is
//! fresh (the window slides); one inside the window is fresh if its bit is clear; one below the
//! window is refused (too old to tell). Sequence number 0 is never valid.
//!
//! The window is consulted only after the datagram authenticated (a forged number must not
//! move it), and updated only after the whole datagram was accepted.

/// Width of the window (sequence numbers).
pub const WINDOW: u64 = 1024;
const WORDS: usize = (WINDOW / 64) as usize;

/// The window of one direction of one session.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReplayWindow {
    top: u64,
    /// Bit `i` (word `i / 64`, bit `i % 64`) set: `top − i` was accepted.
    bits: [u64; WORDS],
}

impl Default for ReplayWindow {
    fn default() -> Self {
        Self::new()
    }
}

impl ReplayWindow {
    /// Nothing accepted yet.
    pub fn new() -> Self {
        ReplayWindow {
            top: 0,
            bits: [0; WORDS],
        }
    }

    /// A window that treats every number up to and including `seq` as seen (a session bound by
    /// the frame `seq`: what came before it belongs to the handshake and is never fresh again).
    pub fn starting_at(seq: u64) -> Self {
        ReplayWindow {
            top: seq,
            bits: [u64::MAX; WORDS],
        }
    }

    /// Highest number accepted.
    pub fn top(&self) -> u64 {
        self.top
    }

    /// Whether `seq` would be fresh.
    pub fn check(&self, seq: u64) -> bool {
        if seq == 0 {
            return false;
        }
        if seq > self.top {
            return true;
        }
        let off = self.top - seq;
        off < WINDOW && self.bits[(off / 64) as usize] & (1 << (off % 64)) == 0
    }

    /// Record `seq` as accepted (call only when [`ReplayWindow::check`] said fresh).
    pub fn accept(&mut self, seq: u64) {
        if seq > self.top {
            self.shift(seq - self.top);
            self.top = seq;
            self.bits[0] |= 1;
        } else {
            let off = self.top - seq;
            if off < WINDOW {
                self.bits[(off / 64) as usize] |= 1 << (off % 64);
            }
        }
    }

    /// Check and accept in one step: whether `seq` was fresh.
    pub fn check_and_accept(&mut self, seq: u64) -> bool {
        let fresh = self.check(seq);
        if fresh {
            self.accept(seq);
        }
        fresh
    }

    /// Move every bit `d` places toward older numbers.
    fn shift(&mut self, d: u64) {
        if d >= WINDOW {
            self.bits = [0; WORDS];
            return;
        }
        let ws = (d / 64) as usize;
        let bs = (d % 64) as u32;
        for i in (0..WORDS).rev() {
            let mut v = 0u64;
            if i >= ws {
                v = self.bits[i - ws] << bs;
                if bs > 0 && i > ws {
                    v |= self.bits[i - ws - 1] >> (64 - bs);
                }
            }
            self.bits[i] = v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::collections::BTreeSet;

    /// Reference model: the set of accepted numbers and the highest.
    fn model_fresh(seen: &BTreeSet<u64>, seq: u64) -> bool {
        let top = seen.iter().next_back().copied().unwrap_or(0);
        seq != 0 && (seq > top || (top - seq < WINDOW && !seen.contains(&seq)))
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]
        #[test]
        fn window_matches_a_set_model(ops in proptest::collection::vec((0u64..3000, any::<bool>()), 1..400)) {
            let mut w = ReplayWindow::new();
            let mut seen = BTreeSet::new();
            let mut base = 0u64;
            for (x, jump) in ops {
                // Mostly near the top, sometimes far ahead.
                base += if jump { x } else { 0 };
                let seq = base.saturating_sub(x % 1500) + x % 3;
                let want = model_fresh(&seen, seq);
                prop_assert_eq!(w.check(seq), want, "seq {} top {}", seq, w.top());
                prop_assert_eq!(w.check_and_accept(seq), want);
                if want { seen.insert(seq); }
                prop_assert!(!w.check(seq));
            }
        }
    }

    #[test]
    fn edges() {
        let mut w = ReplayWindow::new();
        assert!(!w.check(0));
        assert!(w.check_and_accept(5));
        assert!(!w.check_and_accept(5));
        assert!(w.check_and_accept(3));
        assert!(w.check_and_accept(5 + WINDOW - 1));
        // 5 is now at the far edge of the window, 4 below it.
        assert!(!w.check(5));
        assert!(!w.check(4));
        assert!(w.check(6));
        let s = ReplayWindow::starting_at(100);
        assert!(!s.check(100));
        assert!(!s.check(1));
        assert!(s.check(101));
        let mut far = ReplayWindow::new();
        far.accept(1);
        far.accept(u64::MAX);
        assert!(!far.check(1));
        assert!(far.check(u64::MAX - 1));
    }
}
