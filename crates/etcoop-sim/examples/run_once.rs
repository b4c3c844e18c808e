//! One run of a scenario, for profiling and instruction counts:
//! `valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*Compiled::run*'
//! target/release/examples/run_once paper [KEY=VALUE ...]` counts the run alone (not the
//! scenario loading). Prints rows, RK4 steps and the wall time.
fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "paper".into());
    let sets: Vec<String> = args.collect();
    let c = etcoop_scenario::load(&name, &sets).expect("scenario loads");
    let t = std::time::Instant::now();
    let (out, _) = c.run().expect("run starts");
    println!(
        "{name}: {} rows, {} RK4 steps in {:.1} ms",
        out.trace.nrows(),
        out.summary.plant_steps,
        t.elapsed().as_secs_f64() * 1e3
    );
}
