//! Run the paper's 3-D chain under a 3-D law from the command line (a tuning and inspection
//! aid; the scenario layer is the supported way): `cargo run --release -p etcoop-sim --example
//! spatial_run -- [key=value …]` with keys `law` (proposed|auab|ab), `trigger` (tt|lyap),
//! `dt`, `T`, `xi`, `eps`, `c2`, `c3`, `c1`, `kappa`, `dmax`, `payload` (belief fraction of the object's mass and inertia), `gpay`
//! (payload adaptation gain), `mode` (full|servo), `csv` (write the trace to this file).
use etcoop_model::spatial::presets::{paper_3d_ik_guess, paper_3d_system};
use etcoop_model::spatial::se3::Pose;
use etcoop_sim::controllers::adaptive_backstepping::Variant;
use etcoop_sim::controllers::spatial_backstepping::{
    driven_joints, SpatialBackstepping, SpatialBacksteppingParams, SpatialMode,
};
use etcoop_sim::disturbance::Disturbance;
use etcoop_sim::plant::DivergenceLimits;
use etcoop_sim::reference::Trajectory;
use etcoop_sim::spatial_plant::{JointServo, SpatialPlant, SpatialStart};
use etcoop_sim::triggers::lyapunov::{Lyapunov, LyapunovParams};
use etcoop_sim::triggers::time_triggered::TimeTriggered;
use etcoop_sim::triggers::TriggerRule;
use etcoop_sim::{Blocks, RunConfig, Simulation};

/// Counts (and optionally logs) why the wrapped Lyapunov rule fired, with an optional dwell
/// time (no evaluation within `dwell` s of the last event: a time-regularised rule).
struct Logged {
    rule: Lyapunov,
    log: bool,
    dwell: f64,
    last: f64,
    /// Events by the Lyapunov part, by the internal-force companion; events after 2 s.
    counts: std::sync::Arc<std::sync::Mutex<[u64; 3]>>,
}
impl TriggerRule for Logged {
    fn name(&self) -> String {
        self.rule.name()
    }
    fn decide(
        &mut self,
        ctx: &etcoop_sim::triggers::TriggerContext,
        x: &mut [f64],
    ) -> Result<bool, etcoop_sim::SimError> {
        if !ctx.first && ctx.t - self.last < self.dwell - 1e-9 {
            return Ok(false);
        }
        let fire = self.rule.decide(ctx, x)?;
        if fire {
            self.last = ctx.t;
        }
        if fire && !ctx.first {
            if let Some(s) = ctx.signals {
                let p = &self.rule.p;
                let lt =
                    etcoop_sim::triggers::lyapunov::lyapunov_term(ctx, &s.eta_e3, p.cauchy_schwarz);
                let mut buf = Vec::new();
                let it =
                    etcoop_sim::triggers::lyapunov::internal_term(ctx, &s.internal_map, &mut buf);
                let by_lyap = lt - p.xi * s.dissipation - p.epsilon >= 0.0;
                let mut c = self.counts.lock().unwrap();
                c[if by_lyap { 0 } else { 1 }] += 1;
                if ctx.t >= 2.0 {
                    c[2] += 1;
                }
                if self.log {
                    let em: Vec<String> = (0..ctx.tau.len())
                        .map(|j| format!("{:.2}", ctx.em(j)))
                        .collect();
                    println!("t={:.2} {} lyap {:.3e} xiD {:.3e} |ηe3| {:.2e} |em| {:.2e} int {:.3} ef {:.3} em [{}]", ctx.t, if by_lyap { "L" } else { "F" }, lt, p.xi * s.dissipation, s.eta_e3.iter().map(|v| v*v).sum::<f64>().sqrt(), ctx.em_norm(), it, s.internal_force_error, em.join(" "));
                }
            }
        }
        Ok(fire)
    }
}

fn main() {
    let args: std::collections::HashMap<String, String> = std::env::args()
        .skip(1)
        .filter_map(|a| {
            a.split_once('=')
                .map(|(k, v)| (k.to_string(), v.to_string()))
        })
        .collect();
    let get = |k: &str, d: f64| args.get(k).map(|v| v.parse().unwrap()).unwrap_or(d);
    let mut sys = paper_3d_system();
    for a in &mut sys.arms {
        for (j, b) in a.bodies.iter_mut().enumerate() {
            b.effort_limit = Some(if j < 3 { 50.0 } else { 20.0 });
        }
    }
    let mut p = SpatialBacksteppingParams::default();
    p.c2 = [get("c2", p.c2[0]); 4];
    p.c1 = [get("c1", p.c1[0]); 4];
    p.c3 = get("c3", p.c3);
    p.kappa = get("kappa", p.kappa);
    p.damping_max = get("dmax", p.damping_max);
    p.delta = get("delta", p.delta);
    p.adaptation.payload = get("gpay", p.adaptation.payload);
    p.adaptation.payload_inertia = get("gin", p.adaptation.payload_inertia);
    p.force.kfi = get("kfi", p.force.kfi);
    p.force.kfp = get("kfp", p.force.kfp);
    let mode = args.get("mode").map(|s| s.as_str()).unwrap_or("full");
    p.mode = if mode == "servo" {
        SpatialMode::WristServo
    } else {
        SpatialMode::Full
    };
    let variant = match args.get("law").map(|s| s.as_str()).unwrap_or("proposed") {
        "ab" => Variant::Ab,
        "auab" => Variant::Auab,
        _ => Variant::Proposed,
    };
    let dt = get("dt", 0.05);
    let duration = get("T", 6.3);
    let counts = std::sync::Arc::new(std::sync::Mutex::new([0u64; 3]));
    let trigger: Box<dyn TriggerRule> =
        match args.get("trigger").map(|s| s.as_str()).unwrap_or("lyap") {
            "tt" => Box::new(TimeTriggered),
            "rel" => Box::new(etcoop_sim::triggers::relative::Relative {
                delta: get("rdelta", 0.02),
                m1: get("m1", 0.1),
            }),
            _ => Box::new(Logged {
                rule: Lyapunov::new(LyapunovParams {
                    xi: get("xi", 0.9),
                    epsilon: get("eps", 0.01),
                    xi_f: get("xif", 0.3),
                    epsilon_f: get("epsf", 2.0),
                    internal_force: get("ifc", 1.0) > 0.0,
                    cauchy_schwarz: get("cs", 1.0) > 0.0,
                }),
                log: get("log", 0.0) > 0.0,
                dwell: get("dwell", 0.0),
                last: 0.0,
                counts: counts.clone(),
            }),
        };
    let start = SpatialStart {
        pose: Pose::from_translation([get("x0", 0.15), 0.0, 0.1]),
        twist: [0.0; 6],
        q_guess: paper_3d_ik_guess(),
    };
    let mut plant = SpatialPlant::new(
        sys.clone(),
        Disturbance::None,
        DivergenceLimits::default(),
        start,
    );
    if p.mode == SpatialMode::WristServo {
        let kp = get("skp", 200.0);
        let kd = get("skd", 5.0);
        let servos = driven_joints(&sys, SpatialMode::WristServo)
            .iter()
            .map(|d| {
                if *d {
                    None
                } else {
                    Some(JointServo { kp, kd })
                }
            })
            .collect();
        plant = plant.with_servos(servos);
    }
    let cfg = RunConfig {
        scenario: "paper-3d".into(),
        duration,
        sample_time: dt,
        plant_step: 0.001,
        x0: [get("x0", 0.15), 0.1, 0.0],
        v0: [0.0; 3],
        reference: Some(Trajectory::Lemniscate {
            center: [0.1, 0.1],
            amplitude: get("amp", 0.05),
            rate: get("rate", 1.0),
            phi: 0.0,
        }),
        continuous: false,
        trigger_reference: Default::default(),
        sensors: Default::default(),
        seed: 1,
        kernels: None,
        integrator: Default::default(),
    };
    // The controller's belief: the payload scaled by `payload` (0 = unknown, as paper-3d).
    let mut belief = sys.clone();
    belief.object.mass *= get("payload", 0.0);
    belief.object.inertia *= get("payload", 0.0);
    let ctrl = SpatialBackstepping::new(variant, p, belief);
    let blocks = Blocks {
        controller: Box::new(ctrl),
        trigger,
        channel: Box::new(etcoop_net::ideal::IdealChannel::new()),
    };
    let t0 = std::time::Instant::now();
    let mut sim = Simulation::new(cfg, plant, blocks).expect("start");
    let np = sim
        .controller_state_part("lambda_hat")
        .map(|l| l.len())
        .unwrap_or(0);
    let mut marks = vec![];
    for tm in [0.25, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0] {
        sim.run_until(tm);
        if let Some(l) = sim.controller_state_part("lambda_hat") {
            marks.push(format!("{tm}:{:.2}", l[np - 7]));
        }
    }
    sim.run();
    println!("m_hat: {}", marks.join(" "));
    let err = sim.error().map(|e| e.to_string());
    let (out, comm) = sim.finish();
    let m = etcoop_sim::metrics::compute(&out.trace, dt, 2.0, comm.payload_bits, 10);
    let tr = &out.trace;
    // roll from the quaternion, max |ϱ| after 2 s; and mass estimate at the end.
    let (cw, cx, cy, cz) = (
        tr.col_index("quat_w").unwrap(),
        tr.col_index("quat_x").unwrap(),
        tr.col_index("quat_y").unwrap(),
        tr.col_index("quat_z").unwrap(),
    );
    let ct = tr.col_index("t").unwrap();
    let mut roll_max: f64 = 0.0;
    for r in 0..tr.nrows() {
        let row = tr.row(r);
        if row[ct] < 2.0 {
            continue;
        }
        let rm = etcoop_model::spatial::se3::quat_to_rotation([row[cw], row[cx], row[cy], row[cz]]);
        roll_max = roll_max.max((-rm[(1, 2)]).atan2(rm[(1, 1)]).abs());
    }
    println!(
        "{}: status {:?} {:?}; max|e| after 2 s = ({:.3} mm, {:.3} mm, {:.3} mrad), roll {:.3} mrad; IAV ({:.3}, {:.3}, {:.3}) mm·s; N = {} / {} (saving {:.1} %), inter-event mean {:.3} s min {:.3}; FI RMS after 2 s {:.3} N; wall {:.2} s",
        mode, out.summary.diverged, err,
        1e3 * m.max_error_after_window[0], 1e3 * m.max_error_after_window[1], 1e3 * m.max_error_after_window[2], 1e3 * roll_max,
        1e3 * m.iav_error[0], 1e3 * m.iav_error[1], 1e3 * m.iav_error[2],
        m.transmissions, m.transmissions_tt, 100.0 * m.bandwidth_saving, m.inter_event.mean_s, m.inter_event.min_s,
        m.internal_force_rms_after_window, t0.elapsed().as_secs_f64()
    );
    let c = *counts.lock().unwrap();
    println!(
        "events: lyapunov {} companion {} after-2s {}",
        c[0], c[1], c[2]
    );
    if let Some(path) = args.get("csv") {
        tr.write_csv(std::fs::File::create(path).unwrap()).unwrap();
    }
}
