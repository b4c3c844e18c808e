//! The simulation hot path does not allocate: a run twice as long makes (almost) no more heap
//! allocations. Counted with a counting global allocator around `etcoop_sim::run` (the
//! scenario is compiled and the blocks are built before counting). The only growth allowed is
//! the amortised doubling of the channel's per-delivery delay log (`NetStats::delays`), a few
//! reallocations per doubling of the run length.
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

fn allocations(duration: &str, extra: &[&str]) -> u64 {
    let mut sets = vec![format!("duration={duration}")];
    sets.extend(extra.iter().map(|s| s.to_string()));
    let c = etcoop_scenario::load("paper", &sets).unwrap();
    let mut plant = c.plant();
    let mut ctrl = c.controller();
    let mut trig = c.trigger();
    let mut chan = c.channel();
    let before = ALLOCS.load(Ordering::Relaxed);
    let (out, _) = etcoop_sim::run(
        &c.run,
        &mut plant,
        etcoop_sim::Blocks {
            controller: ctrl.as_mut(),
            trigger: trig.as_mut(),
            channel: chan.as_mut(),
        },
    )
    .unwrap();
    let n = ALLOCS.load(Ordering::Relaxed) - before;
    assert!(!out.summary.diverged);
    n
}

#[test]
fn the_closed_loop_does_not_allocate_per_step() {
    for extra in [
        &[][..],
        &[
            "trigger={kind=\"tt\"}",
            "network={kind=\"bernoulli\",loss_prob=0.1}",
        ][..],
        &[
            "controller={kind=\"et-smc\"}",
            "trigger={kind=\"state-error\",rho=0.1,beta=0.5,lipschitz=0.5}",
        ][..],
        &[
            "controller={kind=\"et-ac\"}",
            "trigger={kind=\"switching\",delta=0.1,m1=0.5,m2=2.0,level=20.0}",
        ][..],
    ] {
        let short = allocations("1.0", extra);
        let long = allocations("2.0", extra);
        println!("{extra:?}: {short} allocations for 1 s, {long} for 2 s");
        // 100 more samples, 1000 more RK4 steps: at most a few amortised reallocations.
        assert!(
            long <= short + 4,
            "{extra:?}: {short} allocations for 1 s but {long} for 2 s"
        );
    }
}
