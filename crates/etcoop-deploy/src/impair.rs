//! Seeded fault injection on the sending side: `--impair loss=0.2,delay=5ms,dup=0.05,reorder=0.05`.
//!
//! Every datagram a program sends goes through its [`Impairer`], which decides, in this order
//! and with one seeded stream of draws per program:
//! 1. **loss** `p`: dropped with probability `p` (never reaches the socket);
//! 2. **dup** `p`: with probability `p` a second, identical copy is sent (the receiver's replay
//!    window drops it and counts it as `rejected_replay`);
//! 3. per copy, **delay** `d` plus a uniform extra in `[0, jitter]`;
//! 4. per copy, **reorder** `p`: with probability `p` held back a further `hold` (default 2 ms),
//!    so that datagrams sent within that time overtake it.
//!
//! A held datagram is sent when its time comes (the programs' waits wake up for it). Keys:
//! `loss`, `dup`, `reorder` (probabilities in [0, 1)), `delay`, `jitter`, `hold` (durations with a
//! unit: `ns`, `us`, `ms`, `s`, at most 10 s), `seed` (u64; default: the scenario seed, one
//! stream per side).
use crate::error::DeployError;
use etcoop_net::Rng;
use serde::Serialize;
use std::collections::VecDeque;
use std::net::SocketAddr;
use std::time::{Duration, Instant};

/// The impairment parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Impairment {
    /// Loss probability.
    pub loss: f64,
    /// Duplication probability.
    pub dup: f64,
    /// Reordering probability.
    pub reorder: f64,
    /// Fixed delay.
    pub delay: Duration,
    /// Uniform extra delay, at most.
    pub jitter: Duration,
    /// Extra hold of a reordered datagram.
    pub hold: Duration,
    /// Seed (None: derived from the scenario seed).
    pub seed: Option<u64>,
}

impl Default for Impairment {
    fn default() -> Self {
        Impairment {
            loss: 0.0,
            dup: 0.0,
            reorder: 0.0,
            delay: Duration::ZERO,
            jitter: Duration::ZERO,
            hold: Duration::from_millis(2),
            seed: None,
        }
    }
}

fn bad(spec: &str, reason: impl Into<String>) -> DeployError {
    DeployError::Impair {
        spec: clip(spec),
        reason: reason.into(),
    }
}

fn clip(s: &str) -> String {
    if s.chars().count() > 60 {
        format!("{}…", s.chars().take(60).collect::<String>())
    } else {
        s.to_string()
    }
}

/// Parse a duration with a unit (`5ms`, `250us`, `0.5s`, `100ns`).
pub fn parse_duration(v: &str) -> Result<Duration, String> {
    let v = v.trim();
    let split = v
        .find(|c: char| c.is_ascii_alphabetic())
        .ok_or_else(|| format!("`{}` needs a unit (ns, us, ms, s)", clip(v)))?;
    let (num, unit) = v.split_at(split);
    let x: f64 = num
        .trim()
        .parse()
        .map_err(|_| format!("`{}` is not a number", clip(num)))?;
    let scale = match unit {
        "ns" => 1e-9,
        "us" | "µs" => 1e-6,
        "ms" => 1e-3,
        "s" => 1.0,
        u => return Err(format!("unknown unit `{}` (ns, us, ms, s)", clip(u))),
    };
    let secs = x * scale;
    if !(secs.is_finite() && (0.0..=10.0).contains(&secs)) {
        return Err(format!("`{}` must be between 0 and 10 s", clip(v)));
    }
    Ok(Duration::from_secs_f64(secs))
}

impl Impairment {
    /// Parse `key=value,key=value…` (an empty spec is no impairment).
    pub fn parse(spec: &str) -> Result<Self, DeployError> {
        let mut m = Impairment::default();
        let mut seen = Vec::new();
        for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (k, v) = item
                .split_once('=')
                .ok_or_else(|| bad(spec, format!("`{}` is not key=value", clip(item))))?;
            let (k, v) = (k.trim(), v.trim());
            if seen.contains(&k.to_string()) {
                return Err(bad(spec, format!("`{}` given twice", clip(k))));
            }
            seen.push(k.to_string());
            let prob = || -> Result<f64, DeployError> {
                let p: f64 = v
                    .parse()
                    .map_err(|_| bad(spec, format!("{k}: `{}` is not a number", clip(v))))?;
                if !(0.0..1.0).contains(&p) {
                    return Err(bad(spec, format!("{k}: must be in [0, 1), got {p}")));
                }
                Ok(p)
            };
            let dur = || parse_duration(v).map_err(|r| bad(spec, format!("{k}: {r}")));
            match k {
                "loss" => m.loss = prob()?,
                "dup" => m.dup = prob()?,
                "reorder" => m.reorder = prob()?,
                "delay" => m.delay = dur()?,
                "jitter" => m.jitter = dur()?,
                "hold" => m.hold = dur()?,
                "seed" => {
                    m.seed = Some(
                        v.parse()
                            .map_err(|_| bad(spec, format!("seed: `{}` is not a u64", clip(v))))?,
                    )
                }
                other => {
                    return Err(bad(
                        spec,
                        format!(
                            "unknown key `{}` (loss, delay, jitter, dup, reorder, hold, seed)",
                            clip(other)
                        ),
                    ))
                }
            }
        }
        Ok(m)
    }

    /// Whether it changes anything.
    pub fn is_none(&self) -> bool {
        self.loss == 0.0
            && self.dup == 0.0
            && self.reorder == 0.0
            && self.delay.is_zero()
            && self.jitter.is_zero()
    }
}

/// Counters of an impairer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct ImpairCounters {
    /// Datagrams handed to it.
    pub submitted: u64,
    /// Dropped (loss).
    pub dropped: u64,
    /// Extra copies made (dup).
    pub duplicated: u64,
    /// Copies held back for reordering.
    pub reordered: u64,
    /// Copies sent later than submitted (delay, jitter or reorder).
    pub delayed: u64,
    /// Copies put on the socket.
    pub sent: u64,
}

/// The sending-side fault injector of one program.
pub struct Impairer {
    cfg: Impairment,
    rng: Rng,
    /// Held copies, in due order (ties: submission order).
    queue: VecDeque<(Instant, SocketAddr, Vec<u8>)>,
    /// Counters.
    pub counters: ImpairCounters,
}

impl Impairer {
    /// An impairer with `cfg`, its stream seeded by `cfg.seed` or else `default_seed`.
    pub fn new(cfg: Impairment, default_seed: u64, stream: u64) -> Self {
        let rng = Rng::new(cfg.seed.unwrap_or(default_seed)).fork(stream);
        Impairer {
            cfg,
            rng,
            queue: VecDeque::new(),
            counters: ImpairCounters::default(),
        }
    }

    /// The parameters.
    pub fn config(&self) -> &Impairment {
        &self.cfg
    }

    /// Submit datagram `d` for `to` at `now`; copies due now go to `send` at once. Returns the
    /// copies that will reach the socket (0 when lost, 2 when duplicated).
    pub fn submit(
        &mut self,
        now: Instant,
        to: SocketAddr,
        d: &[u8],
        send: &mut dyn FnMut(SocketAddr, &[u8]),
    ) -> u64 {
        self.counters.submitted += 1;
        if self.cfg.is_none() {
            self.counters.sent += 1;
            send(to, d);
            return 1;
        }
        if self.cfg.loss > 0.0 && self.rng.uniform() < self.cfg.loss {
            self.counters.dropped += 1;
            return 0;
        }
        let copies = if self.cfg.dup > 0.0 && self.rng.uniform() < self.cfg.dup {
            self.counters.duplicated += 1;
            2
        } else {
            1
        };
        for _ in 0..copies {
            let mut hold = self.cfg.delay;
            if !self.cfg.jitter.is_zero() {
                hold += self.cfg.jitter.mul_f64(self.rng.uniform());
            }
            if self.cfg.reorder > 0.0 && self.rng.uniform() < self.cfg.reorder {
                self.counters.reordered += 1;
                hold += self.cfg.hold;
            }
            if hold.is_zero() {
                self.counters.sent += 1;
                send(to, d);
            } else {
                self.counters.delayed += 1;
                let due = now + hold;
                let at = self.queue.partition_point(|(t, _, _)| *t <= due);
                self.queue.insert(at, (due, to, d.to_vec()));
            }
        }
        self.flush(now, send);
        copies
    }

    /// Send every held copy due by `now`.
    pub fn flush(&mut self, now: Instant, send: &mut dyn FnMut(SocketAddr, &[u8])) {
        while self.queue.front().is_some_and(|(t, _, _)| *t <= now) {
            if let Some((_, to, d)) = self.queue.pop_front() {
                self.counters.sent += 1;
                send(to, &d);
            }
        }
    }

    /// When the next held copy is due.
    pub fn next_due(&self) -> Option<Instant> {
        self.queue.front().map(|(t, _, _)| *t)
    }

    /// Copies still held.
    pub fn pending(&self) -> usize {
        self.queue.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_the_issue_example_and_refuse_bad_specs() {
        let m = Impairment::parse("loss=0.2,delay=5ms,dup=0.05,reorder=0.05").unwrap();
        assert_eq!(m.loss, 0.2);
        assert_eq!(m.delay, Duration::from_millis(5));
        assert_eq!(m.dup, 0.05);
        assert_eq!(m.reorder, 0.05);
        assert!(Impairment::parse("").unwrap().is_none());
        let m = Impairment::parse("jitter=250us, hold=1.5ms, seed=9").unwrap();
        assert_eq!(m.jitter, Duration::from_micros(250));
        assert_eq!(m.hold, Duration::from_micros(1500));
        assert_eq!(m.seed, Some(9));
        for (spec, needle) in [
            ("loss=1", "[0, 1)"),
            ("loss=-0.1", "[0, 1)"),
            ("loss=nan", "[0, 1)"),
            ("loss=x", "not a number"),
            ("delay=5", "unit"),
            ("delay=5h", "unknown unit"),
            ("delay=20s", "between 0 and 10 s"),
            ("bogus=1", "unknown key"),
            ("loss", "key=value"),
            ("loss=0.1,loss=0.2", "twice"),
            ("seed=-1", "u64"),
        ] {
            let e = Impairment::parse(spec).unwrap_err().to_string();
            assert!(e.contains(needle), "{spec}: {e}");
            assert!(e.starts_with("--impair"), "{e}");
        }
    }

    #[test]
    fn counters_add_up_and_are_seeded() {
        let cfg = Impairment::parse("loss=0.3,dup=0.2,reorder=0.1,delay=1ms,seed=5").unwrap();
        let run = || {
            let mut im = Impairer::new(cfg.clone(), 0, 1);
            let t0 = Instant::now();
            let mut out = Vec::new();
            let to: SocketAddr = "127.0.0.1:9".parse().unwrap();
            let mut passed = 0;
            for i in 0..2000u32 {
                let now = t0 + Duration::from_micros(100 * u64::from(i));
                passed += im.submit(now, to, &i.to_le_bytes(), &mut |_, d| out.push(d.to_vec()));
            }
            im.flush(t0 + Duration::from_secs(10), &mut |_, d| {
                out.push(d.to_vec())
            });
            assert_eq!(passed as usize, out.len());
            (im.counters, out)
        };
        let (c, out) = run();
        assert_eq!(c.submitted, 2000);
        assert_eq!(c.sent as usize, out.len());
        assert_eq!(c.sent, c.submitted - c.dropped + c.duplicated);
        let frac = c.dropped as f64 / 2000.0;
        assert!((0.25..0.35).contains(&frac), "{frac}");
        assert!(c.reordered > 0);
        // Some copies were overtaken.
        let order: Vec<u32> = out
            .iter()
            .map(|d| u32::from_le_bytes([d[0], d[1], d[2], d[3]]))
            .collect();
        assert!(order.windows(2).any(|w| w[1] < w[0]));
        assert_eq!(run(), (c, out), "same seed, same decisions");
    }
}
