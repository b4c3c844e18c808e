//! Event queue of a discrete-event simulation: a binary min-heap keyed on `(time, insertion)`.
//!
//! Model: each event carries a time `t` (s) and the value of a monotone insertion counter.
//! [`EventQueue::pop`] returns the event with the smallest `t`; among events with equal `t`
//! the one pushed first comes out first (FIFO tie rule), so a run is a deterministic
//! function of the order of `push` calls. Times are compared with `f64::total_cmp`; NaN
//! times are rejected at `push` (replaced by `+inf`, i.e. never before a finite event).
//!
//! Complexity: `push`/`pop` O(log n); the heap's storage is reused (no allocation once it
//! has reached its working size).
//!
//! Reference: Cormen et al., *Introduction to Algorithms*, 3rd ed., §6.5 (priority queues).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

#[derive(Debug, Clone)]
struct Entry<E> {
    t: f64,
    seq: u64,
    ev: E,
}

impl<E> PartialEq for Entry<E> {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl<E> Eq for Entry<E> {}
impl<E> PartialOrd for Entry<E> {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl<E> Ord for Entry<E> {
    /// Reversed so that `BinaryHeap` (a max-heap) pops the earliest `(t, seq)`.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .t
            .total_cmp(&self.t)
            .then_with(|| other.seq.cmp(&self.seq))
    }
}

/// Min-heap of timed events with FIFO order on equal times.
#[derive(Debug, Clone)]
pub struct EventQueue<E> {
    heap: BinaryHeap<Entry<E>>,
    next_seq: u64,
}

impl<E> Default for EventQueue<E> {
    fn default() -> Self {
        Self::new()
    }
}

impl<E> EventQueue<E> {
    /// Empty queue.
    pub fn new() -> Self {
        Self {
            heap: BinaryHeap::new(),
            next_seq: 0,
        }
    }

    /// Empty queue with room for `n` events.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            heap: BinaryHeap::with_capacity(n),
            next_seq: 0,
        }
    }

    /// Schedule `ev` at time `t` (s).
    pub fn push(&mut self, t: f64, ev: E) {
        let t = if t.is_nan() { f64::INFINITY } else { t };
        let seq = self.next_seq;
        self.next_seq += 1;
        self.heap.push(Entry { t, seq, ev });
    }

    /// Remove and return the earliest event (FIFO among equal times).
    pub fn pop(&mut self) -> Option<(f64, E)> {
        self.heap.pop().map(|e| (e.t, e.ev))
    }

    /// Time of the earliest event, if any.
    pub fn peek_time(&self) -> Option<f64> {
        self.heap.peek().map(|e| e.t)
    }

    /// Earliest event without removing it.
    pub fn peek(&self) -> Option<(f64, &E)> {
        self.heap.peek().map(|e| (e.t, &e.ev))
    }

    /// Number of pending events.
    pub fn len(&self) -> usize {
        self.heap.len()
    }

    /// `true` when no event is pending.
    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }

    /// Drop every pending event (keeps the storage and the insertion counter).
    pub fn clear(&mut self) {
        self.heap.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pops_in_time_order_fifo_on_ties() {
        let mut q = EventQueue::new();
        q.push(2.0, "c");
        q.push(1.0, "a");
        q.push(2.0, "d");
        q.push(1.0, "b");
        q.push(0.5, "z");
        let order: Vec<_> = std::iter::from_fn(|| q.pop()).collect();
        assert_eq!(
            order,
            vec![(0.5, "z"), (1.0, "a"), (1.0, "b"), (2.0, "c"), (2.0, "d")]
        );
        assert!(q.is_empty());
    }

    #[test]
    fn nan_goes_last() {
        let mut q = EventQueue::new();
        q.push(f64::NAN, 1);
        q.push(1e300, 2);
        assert_eq!(q.peek_time(), Some(1e300));
        assert_eq!(q.pop(), Some((1e300, 2)));
        assert_eq!(q.pop(), Some((f64::INFINITY, 1)));
    }

    #[test]
    fn many_random_events_sorted() {
        let mut rng = crate::rng::Rng::new(11);
        let mut q = EventQueue::with_capacity(1000);
        for i in 0..1000u32 {
            q.push((rng.below(50)) as f64, i);
        }
        let mut last = (f64::NEG_INFINITY, 0u32);
        while let Some((t, i)) = q.pop() {
            assert!(t > last.0 || (t == last.0 && i > last.1));
            last = (t, i);
        }
    }
}

/// Deliveries already decided at submit time, released by time (used by the simple models).
///
/// Holds `(submit time, frame)` keyed on the delivery time; FIFO on equal delivery times.
#[derive(Debug, Clone, Default)]
pub(crate) struct ScheduledDeliveries {
    q: EventQueue<(f64, crate::channel::Frame)>,
    clock: f64,
}

impl ScheduledDeliveries {
    /// Schedule `frame`, submitted at `submit`, for delivery at `at`.
    pub(crate) fn schedule(&mut self, at: f64, submit: f64, frame: crate::channel::Frame) {
        self.q.push(at, (submit, frame));
    }

    /// Current clock (s).
    pub(crate) fn clock(&self) -> f64 {
        self.clock
    }

    /// The [`crate::channel::Channel::advance_until`] contract over the scheduled deliveries;
    /// records `delivered` and the delay sample in `stats`.
    pub(crate) fn advance(
        &mut self,
        t_limit: f64,
        stats: &mut crate::channel::NetStats,
    ) -> Option<crate::channel::Delivery> {
        match self.q.peek_time() {
            Some(at) if at <= t_limit => {
                let (at, (submit, frame)) = self.q.pop()?;
                self.clock = self.clock.max(at);
                stats.delivered += 1;
                stats.delays.push(at - submit);
                Some(crate::channel::Delivery { at, frame })
            }
            _ => {
                self.clock = self.clock.max(t_limit);
                None
            }
        }
    }
}
