//! The simulation hot path does not allocate: a run twice as long makes (almost) no more heap
//! allocations. Counted with a counting global allocator around the stepping of a
//! `Simulation` (the scenario is compiled and the simulation is built before counting), both
//! with `run()` and sample by sample with `step()` and the state accessors a stepping user
//! reads. The only growth allowed is the amortised doubling of the channel's per-delivery delay
//! log (`NetStats::delays`), a few reallocations per doubling of the run length.
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

struct Counting;
static ALLOCS: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static A: Counting = Counting;

/// How the loop is driven while counting.
#[derive(Clone, Copy, Debug)]
enum Drive {
    /// `Simulation::run()`.
    Run,
    /// `step()` one sample at a time, reading the state after each.
    Step,
}

fn allocations(scenario: &str, duration: &str, extra: &[&str], drive: Drive) -> u64 {
    let mut sets = vec![format!("duration={duration}")];
    sets.extend(extra.iter().map(|s| s.to_string()));
    let c = etcoop_scenario::load(scenario, &sets).unwrap();
    let mut sim = c.simulation().unwrap();
    let mut acc = 0.0;
    let before = ALLOCS.load(Ordering::Relaxed);
    match drive {
        Drive::Run => {
            sim.run();
        }
        Drive::Step => {
            while sim.step() == etcoop_sim::Status::Running {
                acc += sim.t() + sim.q()[0] + sim.qd()[0] + sim.object_pose()[0];
                acc += sim.object_twist()[1] + sim.wrenches()[0] + sim.held_torque()[0];
                acc += sim
                    .controller_state_part("lambda_hat")
                    .map_or(0.0, |l| l[0]);
                acc += sim.trigger_state().len() as f64 + sim.comm().transmissions as f64;
            }
        }
    }
    let n = ALLOCS.load(Ordering::Relaxed) - before;
    assert!(acc.is_finite());
    assert_eq!(sim.status(), etcoop_sim::Status::Finished);
    n
}

#[test]
fn the_closed_loop_does_not_allocate_per_step() {
    for (scenario, extra) in [
        ("paper", &[][..]),
        (
            "paper",
            &[
                "trigger={kind=\"tt\"}",
                "network={kind=\"bernoulli\",loss_prob=0.1}",
            ][..],
        ),
        (
            "paper",
            &[
                "controller={kind=\"et-smc\"}",
                "trigger={kind=\"state-error\",rho=0.1,beta=0.5,lipschitz=0.5}",
            ][..],
        ),
        (
            "paper",
            &[
                "controller={kind=\"et-ac\"}",
                "trigger={kind=\"switching\",delta=0.1,m1=0.5,m2=2.0,level=20.0}",
            ][..],
        ),
        // Kernels (WLAN, a preempting load task): the schedule log and the frame log grow
        // by amortised doubling like the channel's delay log.
        (
            "paper-truetime",
            &[
                "kernels.controller.load=[{name=\"load\",period=0.005,offset=0.0005,priority=1,exec={kind=\"constant\",value=0.002}}]",
            ][..],
        ),
    ] {
        for drive in [Drive::Run, Drive::Step] {
            let short = allocations(scenario, "1.0", extra, drive);
            let long = allocations(scenario, "2.0", extra, drive);
            println!("{scenario} {extra:?} {drive:?}: {short} allocations for 1 s, {long} for 2 s");
            // 100 more samples, 1000 more RK4 steps: at most a few amortised reallocations.
            assert!(
                long <= short + 4,
                "{extra:?} {drive:?}: {short} allocations for 1 s but {long} for 2 s"
            );
        }
    }
}
