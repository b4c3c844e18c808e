//! Payloads (the plaintext inside a datagram): every payload starts with the sender's wall
//! clock at encoding, `sent_ns` (u64, ns since the UNIX epoch; one-way latency = receive time −
//! `sent_ns`, meaningful when both clocks agree, exactly so on one host), then the kind's
//! fields. Integers are little-endian, reals IEEE-754 binary64 little-endian (bit-exact: the
//! lockstep trace depends on it), strings a length (u8 or u16) and UTF-8 bytes. The decoder
//! checks every length against the session's dimensions and limits, refuses trailing bytes
//! and unused fields that are not zero; it never panics. The encoding is canonical: a payload
//! that decodes is exactly the encoding of what it decodes to. Field tables per kind:
//! docs/deploy.md.
use crate::frame::{Kind, MAX_PAYLOAD};
use etcoop_sim::controllers::SpatialMeasurement;
use etcoop_sim::SimError;

/// Longest reason text (Refuse, Abort, Fault), bytes.
pub const MAX_TEXT: usize = 1024;
/// Longest report (Bye), bytes.
pub const MAX_REPORT: usize = MAX_PAYLOAD - 16;

/// Sizes a session's frames carry: joints Σn, wrench components (3k planar, 6k spatial), and
/// whether the sensor frames carry the 3-D object state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dims {
    /// Joints (Σn).
    pub nj: usize,
    /// Wrench components.
    pub k3: usize,
    /// A spatial plant (sensor frames carry position, quaternion and twist).
    pub spatial: bool,
}

/// Loop mode both programs must agree on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// The plant advances a sample only after the controller's answer.
    Lockstep = 1,
    /// Wall-clock pacing; answers arrive when they arrive.
    RealTime = 2,
}

impl Mode {
    /// `lockstep` / `real-time`.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Lockstep => "lockstep",
            Mode::RealTime => "real-time",
        }
    }
}

/// Controller → plant: join.
#[derive(Clone, Debug, PartialEq)]
pub struct Hello {
    /// FNV-1a 64 of the scenario (after overrides); must equal the plant's.
    pub fingerprint: u64,
    /// Requested mode.
    pub mode: Mode,
    /// Dimensions of the controller's scenario.
    pub dims: Dims,
    /// Whether the controller exposes (V, D) (trace columns).
    pub has_signals: bool,
    /// Controller name (summary).
    pub controller: String,
    /// Trigger rule name (summary).
    pub trigger: String,
}

/// Plant → controller: one sample.
#[derive(Clone, Debug, PartialEq)]
pub struct Sensor {
    /// Sample index k (t_k = k · period).
    pub k: u64,
    /// Evaluation time t_k, s.
    pub t: f64,
    /// Control period, s.
    pub dt: f64,
    /// Measurement time (the sample's stamp), s.
    pub meas_t: f64,
    /// q (Σn).
    pub q: Vec<f64>,
    /// q̇ (Σn).
    pub qd: Vec<f64>,
    /// Object pose.
    pub xo: [f64; 3],
    /// Object twist.
    pub xod: [f64; 3],
    /// Wrist wrenches (3k).
    pub wrench: Vec<f64>,
    /// The torque the actuator holds (Σn).
    pub applied: Vec<f64>,
    /// The 3-D object state (spatial sessions only).
    pub spatial: Option<SpatialMeasurement>,
}

/// Controller → plant: the answer for sample `k` (Torque or Hold).
#[derive(Clone, Debug, PartialEq)]
pub struct Answer {
    /// Sample index answered.
    pub k: u64,
    /// Command sequence number (Torque; 0 in a Hold).
    pub seq: u64,
    /// Controller time from receiving the sensor frame to sealing this one, ns.
    pub compute_ns: u64,
    /// The controller's (V, D) after the evaluation, if it has them.
    pub signals: Option<(f64, f64)>,
    /// Torque (Σn; empty in a Hold).
    pub tau: Vec<f64>,
}

/// Controller → plant: the controller's evaluation of sample `k` failed.
#[derive(Clone, Debug, PartialEq)]
pub struct Fault {
    /// Sample index.
    pub k: u64,
    /// The error.
    pub error: SimError,
}

/// How a run ended (End).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EndStatus {
    /// All samples done.
    Finished = 0,
    /// Diverged (or the controller failed).
    Diverged = 1,
    /// The plant was interrupted (Ctrl-C).
    Interrupted = 2,
    /// The plant stopped because the controller went silent or aborted.
    PeerLost = 3,
}

impl EndStatus {
    fn from_u8(b: u8) -> Option<Self> {
        match b {
            0 => Some(EndStatus::Finished),
            1 => Some(EndStatus::Diverged),
            2 => Some(EndStatus::Interrupted),
            3 => Some(EndStatus::PeerLost),
            _ => None,
        }
    }
}

/// A payload.
#[derive(Clone, Debug, PartialEq)]
pub enum Message {
    /// See [`Kind::Hello`].
    Hello(Hello),
    /// Plant's fingerprint and mode.
    Welcome {
        /// Scenario fingerprint.
        fingerprint: u64,
        /// Mode.
        mode: Mode,
    },
    /// Why the plant refused.
    Refuse(String),
    /// Session confirmed.
    Ready,
    /// A checked Noise handshake-init (the plant answers it with its response). It has no
    /// transport payload: the gate reads the Noise message itself.
    HandshakeInit,
    /// A checked Noise handshake response (the controller's session keys are set).
    HandshakeResponse,
    /// See [`Sensor`].
    Sensor(Sensor),
    /// A torque command.
    Torque(Answer),
    /// No command for this sample.
    Hold(Answer),
    /// See [`Fault`].
    Fault(Fault),
    /// Liveness.
    Heartbeat,
    /// The run is over.
    End {
        /// How.
        status: EndStatus,
        /// Trace rows recorded.
        samples: u64,
    },
    /// The controller's report (UTF-8 JSON object).
    Bye(String),
    /// Report received.
    ByeAck,
    /// The controller stops (reason).
    Abort(String),
}

/// A payload that does not decode.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PayloadError(pub &'static str);

impl Message {
    /// The frame kind carrying it.
    pub fn kind(&self) -> Kind {
        match self {
            Message::Hello(_) => Kind::Hello,
            Message::Welcome { .. } => Kind::Welcome,
            Message::Refuse(_) => Kind::Refuse,
            Message::Ready => Kind::Ready,
            Message::HandshakeInit => Kind::HandshakeInit,
            Message::HandshakeResponse => Kind::HandshakeResponse,
            Message::Sensor(_) => Kind::Sensor,
            Message::Torque(_) => Kind::Torque,
            Message::Hold(_) => Kind::Hold,
            Message::Fault(_) => Kind::Fault,
            Message::Heartbeat => Kind::Heartbeat,
            Message::End { .. } => Kind::End,
            Message::Bye(_) => Kind::Bye,
            Message::ByeAck => Kind::ByeAck,
            Message::Abort(_) => Kind::Abort,
        }
    }

    /// Encode with the sender's clock `sent_ns` into `out` (cleared first). Strings longer than
    /// their length field are cut at a character boundary.
    pub fn encode(&self, sent_ns: u64, out: &mut Vec<u8>) {
        out.clear();
        let mut w = Writer(out);
        w.u64(sent_ns);
        match self {
            Message::Hello(h) => {
                w.u64(h.fingerprint);
                w.u8(h.mode as u8);
                w.u16(h.dims.nj as u16);
                w.u16(h.dims.k3 as u16);
                w.u8(u8::from(h.dims.spatial));
                w.u8(u8::from(h.has_signals));
                w.str8(&h.controller);
                w.str8(&h.trigger);
            }
            Message::Welcome { fingerprint, mode } => {
                w.u64(*fingerprint);
                w.u8(*mode as u8);
            }
            Message::Refuse(s) | Message::Abort(s) => w.str16(s, MAX_TEXT),
            // The handshake frames carry a Noise message, never this encoding; the decoder
            // refuses it for them.
            Message::Ready
            | Message::Heartbeat
            | Message::ByeAck
            | Message::HandshakeInit
            | Message::HandshakeResponse => {}
            Message::Sensor(s) => {
                w.u64(s.k);
                w.f64(s.t);
                w.f64(s.dt);
                w.f64(s.meas_t);
                w.f64s(&s.q);
                w.f64s(&s.qd);
                w.f64s(&s.xo);
                w.f64s(&s.xod);
                w.f64s(&s.wrench);
                w.f64s(&s.applied);
                if let Some(sp) = &s.spatial {
                    w.f64s(&sp.position);
                    w.f64s(&sp.quaternion);
                    w.f64s(&sp.twist);
                }
            }
            Message::Torque(a) | Message::Hold(a) => {
                w.u64(a.k);
                w.u64(a.seq);
                w.u64(a.compute_ns);
                match a.signals {
                    Some((v, d)) => {
                        w.u8(1);
                        w.f64(v);
                        w.f64(d);
                    }
                    None => {
                        w.u8(0);
                        w.f64(0.0);
                        w.f64(0.0);
                    }
                }
                if matches!(self, Message::Torque(_)) {
                    w.f64s(&a.tau);
                }
            }
            Message::Fault(f) => {
                w.u64(f.k);
                let (code, t, arm, sigma) = match &f.error {
                    SimError::Diverged { t, .. } => (0u8, *t, 0u64, 0.0),
                    SimError::Singular { t, arm, sigma_min } => (1, *t, *arm as u64, *sigma_min),
                    _ => (2, 0.0, 0, 0.0),
                };
                w.u8(code);
                w.f64(t);
                w.u64(arm);
                w.f64(sigma);
                // A singular configuration is its fields (the text is rebuilt from them).
                let text = match &f.error {
                    SimError::Diverged { reason, .. } => reason.clone(),
                    SimError::Singular { .. } => String::new(),
                    e => e.to_string(),
                };
                w.str16(&text, MAX_TEXT);
            }
            Message::End { status, samples } => {
                w.u8(*status as u8);
                w.u64(*samples);
            }
            Message::Bye(json) => w.str16(json, MAX_REPORT),
        }
    }

    /// Decode a payload of kind `kind` for a session of dimensions `dims`: `(sent_ns, message)`.
    pub fn decode(kind: Kind, p: &[u8], dims: Dims) -> Result<(u64, Message), PayloadError> {
        let mut r = Reader { p, at: 0 };
        let sent = r.u64()?;
        let m = match kind {
            Kind::Hello => {
                let fingerprint = r.u64()?;
                let mode = r.mode()?;
                let nj = r.u16()? as usize;
                let k3 = r.u16()? as usize;
                let spatial = r.bool()?;
                let has_signals = r.bool()?;
                let controller = r.str8()?;
                let trigger = r.str8()?;
                Message::Hello(Hello {
                    fingerprint,
                    mode,
                    dims: Dims { nj, k3, spatial },
                    has_signals,
                    controller,
                    trigger,
                })
            }
            Kind::Welcome => Message::Welcome {
                fingerprint: r.u64()?,
                mode: r.mode()?,
            },
            Kind::Refuse => Message::Refuse(r.str16(MAX_TEXT)?),
            Kind::Abort => Message::Abort(r.str16(MAX_TEXT)?),
            Kind::Ready => Message::Ready,
            Kind::HandshakeInit | Kind::HandshakeResponse => {
                return Err(PayloadError(
                    "a handshake frame carries a Noise message, not a payload",
                ))
            }
            Kind::Heartbeat => Message::Heartbeat,
            Kind::ByeAck => Message::ByeAck,
            Kind::Sensor => {
                let k = r.u64()?;
                let t = r.f64()?;
                let dt = r.f64()?;
                let meas_t = r.f64()?;
                let q = r.f64_vec(dims.nj)?;
                let qd = r.f64_vec(dims.nj)?;
                let xo = r.f64_3()?;
                let xod = r.f64_3()?;
                let wrench = r.f64_vec(dims.k3)?;
                let applied = r.f64_vec(dims.nj)?;
                let spatial = if dims.spatial {
                    let mut sp = SpatialMeasurement::default();
                    for x in sp
                        .position
                        .iter_mut()
                        .chain(sp.quaternion.iter_mut())
                        .chain(sp.twist.iter_mut())
                    {
                        *x = r.f64()?;
                    }
                    Some(sp)
                } else {
                    None
                };
                Message::Sensor(Sensor {
                    k,
                    t,
                    dt,
                    meas_t,
                    q,
                    qd,
                    xo,
                    xod,
                    wrench,
                    applied,
                    spatial,
                })
            }
            Kind::Torque | Kind::Hold => {
                let k = r.u64()?;
                let seq = r.u64()?;
                let compute_ns = r.u64()?;
                let has = r.bool()?;
                let v = r.f64()?;
                let d = r.f64()?;
                let signals = if has {
                    Some((v, d))
                } else if v.to_bits() == 0 && d.to_bits() == 0 {
                    None
                } else {
                    return Err(PayloadError("signals given without their flag"));
                };
                let torque = kind == Kind::Torque;
                let tau = if torque {
                    r.f64_vec(dims.nj)?
                } else {
                    Vec::new()
                };
                if torque && seq == 0 {
                    return Err(PayloadError("torque command with sequence number 0"));
                }
                if !torque && seq != 0 {
                    return Err(PayloadError("hold with a command sequence number"));
                }
                let a = Answer {
                    k,
                    seq,
                    compute_ns,
                    signals,
                    tau,
                };
                if torque {
                    Message::Torque(a)
                } else {
                    Message::Hold(a)
                }
            }
            Kind::Fault => {
                let k = r.u64()?;
                let code = r.u8()?;
                let t = r.f64()?;
                let arm = r.u64()?;
                let sigma_min = r.f64()?;
                let text = r.str16(MAX_TEXT)?;
                let zero = |x: f64| x.to_bits() == 0;
                if code == 1 && !text.is_empty() {
                    return Err(PayloadError("text given for a singular configuration"));
                }
                let error = match code {
                    0 => SimError::Diverged { t, reason: text },
                    1 => SimError::Singular {
                        t,
                        arm: usize::try_from(arm).map_err(|_| PayloadError("arm index"))?,
                        sigma_min,
                    },
                    2 => SimError::Config(text),
                    _ => return Err(PayloadError("unknown fault code")),
                };
                if code == 2 && !(zero(t) && arm == 0 && zero(sigma_min)) {
                    return Err(PayloadError("fault fields given for a configuration error"));
                }
                if code == 0 && !(arm == 0 && zero(sigma_min)) {
                    return Err(PayloadError("singular-only fields in a divergence"));
                }

                Message::Fault(Fault { k, error })
            }
            Kind::End => {
                let status =
                    EndStatus::from_u8(r.u8()?).ok_or(PayloadError("unknown end status"))?;
                Message::End {
                    status,
                    samples: r.u64()?,
                }
            }
            Kind::Bye => Message::Bye(r.str16(MAX_REPORT)?),
        };
        if r.at != p.len() {
            return Err(PayloadError("trailing bytes"));
        }
        Ok((sent, m))
    }
}

struct Writer<'a>(&'a mut Vec<u8>);

impl Writer<'_> {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u16(&mut self, v: u16) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        for x in v {
            self.f64(*x);
        }
    }
    fn str8(&mut self, s: &str) {
        let s = cut(s, 255);
        self.u8(s.len() as u8);
        self.0.extend_from_slice(s.as_bytes());
    }
    fn str16(&mut self, s: &str, max: usize) {
        let s = cut(s, max.min(u16::MAX as usize));
        self.u16(s.len() as u16);
        self.0.extend_from_slice(s.as_bytes());
    }
}

fn cut(s: &str, max: usize) -> &str {
    if s.len() <= max {
        return s;
    }
    let mut e = max;
    while !s.is_char_boundary(e) {
        e -= 1;
    }
    &s[..e]
}

struct Reader<'a> {
    p: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], PayloadError> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.p.len())
            .ok_or(PayloadError("payload too short"))?;
        let s = &self.p[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8, PayloadError> {
        Ok(self.take(1)?[0])
    }
    fn bool(&mut self) -> Result<bool, PayloadError> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(PayloadError("flag not 0 or 1")),
        }
    }
    fn u16(&mut self) -> Result<u16, PayloadError> {
        let b = self.take(2)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }
    fn u64(&mut self) -> Result<u64, PayloadError> {
        let mut a = [0u8; 8];
        a.copy_from_slice(self.take(8)?);
        Ok(u64::from_le_bytes(a))
    }
    fn f64(&mut self) -> Result<f64, PayloadError> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn f64_vec(&mut self, n: usize) -> Result<Vec<f64>, PayloadError> {
        // Length is checked before anything is allocated.
        let b = self.take(n.checked_mul(8).ok_or(PayloadError("size"))?)?;
        Ok(b.chunks_exact(8)
            .map(|c| {
                let mut a = [0u8; 8];
                a.copy_from_slice(c);
                f64::from_le_bytes(a)
            })
            .collect())
    }
    fn f64_3(&mut self) -> Result<[f64; 3], PayloadError> {
        Ok([self.f64()?, self.f64()?, self.f64()?])
    }
    fn mode(&mut self) -> Result<Mode, PayloadError> {
        match self.u8()? {
            1 => Ok(Mode::Lockstep),
            2 => Ok(Mode::RealTime),
            _ => Err(PayloadError("unknown mode")),
        }
    }
    fn utf8(&mut self, n: usize) -> Result<String, PayloadError> {
        let b = self.take(n)?;
        std::str::from_utf8(b)
            .map(str::to_string)
            .map_err(|_| PayloadError("string not UTF-8"))
    }
    fn str8(&mut self) -> Result<String, PayloadError> {
        let n = self.u8()? as usize;
        self.utf8(n)
    }
    fn str16(&mut self, max: usize) -> Result<String, PayloadError> {
        let n = self.u16()? as usize;
        if n > max {
            return Err(PayloadError("string longer than its limit"));
        }
        self.utf8(n)
    }
}

/// One example payload of every kind for dimensions `dims` (tests, fuzz seeds).
pub fn examples(dims: Dims) -> Vec<Message> {
    let v = |n: usize, s: f64| (0..n).map(|i| s * (i as f64 + 0.5)).collect::<Vec<f64>>();
    vec![
        Message::Hello(Hello {
            fingerprint: 0x0123_4567_89ab_cdef,
            mode: Mode::Lockstep,
            dims,
            has_signals: true,
            controller: "proposed".into(),
            trigger: "lyapunov".into(),
        }),
        Message::Welcome {
            fingerprint: 42,
            mode: Mode::RealTime,
        },
        Message::Refuse("scenario fingerprint differs".into()),
        Message::Ready,
        Message::Sensor(Sensor {
            k: 12,
            t: 0.12,
            dt: 0.01,
            meas_t: 0.12,
            q: v(dims.nj, 0.1),
            qd: v(dims.nj, -0.2),
            xo: [0.15, 0.1, -0.0],
            xod: [1e-3, -2e-3, 3e-3],
            wrench: v(dims.k3, 3.0),
            applied: v(dims.nj, 1.5),
            spatial: dims.spatial.then_some(SpatialMeasurement {
                position: [0.1, 0.2, 0.3],
                quaternion: [1.0, 0.0, 0.0, 0.0],
                twist: [0.1, -0.1, 0.2, -0.2, 0.3, -0.3],
            }),
        }),
        Message::Torque(Answer {
            k: 12,
            seq: 5,
            compute_ns: 12_345,
            signals: Some((0.5, 0.25)),
            tau: v(dims.nj, 2.0),
        }),
        Message::Hold(Answer {
            k: 13,
            seq: 0,
            compute_ns: 999,
            signals: None,
            tau: Vec::new(),
        }),
        Message::Fault(Fault {
            k: 14,
            error: SimError::Diverged {
                t: 0.14,
                reason: "controller output tau[2] is not finite".into(),
            },
        }),
        Message::Fault(Fault {
            k: 15,
            error: SimError::Singular {
                t: 0.15,
                arm: 1,
                sigma_min: 1e-9,
            },
        }),
        Message::Heartbeat,
        Message::End {
            status: EndStatus::Finished,
            samples: 629,
        },
        Message::Bye("{\"evaluations\":628}".into()),
        Message::ByeAck,
        Message::Abort("interrupted".into()),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    const DIMS: Dims = Dims {
        nj: 6,
        k3: 6,
        spatial: false,
    };

    #[test]
    fn every_example_round_trips_and_every_truncation_is_refused() {
        let mut buf = Vec::new();
        let spatial = Dims {
            nj: 10,
            k3: 12,
            spatial: true,
        };
        for (m, dims) in examples(DIMS)
            .into_iter()
            .map(|m| (m, DIMS))
            .chain(examples(spatial).into_iter().map(|m| (m, spatial)))
        {
            m.encode(77, &mut buf);
            let (sent, back) = Message::decode(m.kind(), &buf, dims).unwrap();
            assert_eq!(sent, 77);
            assert_eq!(back, m);
            for n in 0..buf.len() {
                assert!(
                    Message::decode(m.kind(), &buf[..n], dims).is_err(),
                    "{m:?} {n}"
                );
            }
            let mut long = buf.clone();
            long.push(0);
            assert!(Message::decode(m.kind(), &long, dims).is_err());
        }
    }

    #[test]
    fn sensor_of_other_dimensions_is_refused() {
        let mut buf = Vec::new();
        let m = examples(DIMS)[4].clone();
        m.encode(1, &mut buf);
        for d in [(5, 6, false), (6, 9, false), (6, 6, true)] {
            let d = Dims {
                nj: d.0,
                k3: d.1,
                spatial: d.2,
            };
            assert!(Message::decode(Kind::Sensor, &buf, d).is_err());
        }
    }

    #[test]
    fn floats_are_bit_exact() {
        let mut buf = Vec::new();
        let weird = [f64::MIN_POSITIVE / 3.0, -0.0, 1.0 + f64::EPSILON, 1e300];
        let m = Message::Torque(Answer {
            k: 1,
            seq: 1,
            compute_ns: 0,
            signals: Some((weird[0], weird[1])),
            tau: weird.to_vec(),
        });
        m.encode(0, &mut buf);
        let d = Dims {
            nj: 4,
            k3: 0,
            spatial: false,
        };
        let (_, back) = Message::decode(Kind::Torque, &buf, d).unwrap();
        let Message::Torque(a) = back else { panic!() };
        for (x, y) in a.tau.iter().zip(weird) {
            assert_eq!(x.to_bits(), y.to_bits());
        }
        assert_eq!(a.signals.unwrap().1.to_bits(), (-0.0f64).to_bits());
    }
}
