//! One passive 6.28 s run of the paper's system (for profiling: `valgrind --tool=callgrind`).
fn main() {
    let sets: Vec<String> = [
        "controller={ kind = \"none\" }",
        "trigger={ kind = \"tt\" }",
        "disturbance.kind=none",
        "plant.min_sigma=1e-9",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let c = etcoop_scenario::load("paper", &sets).expect("paper scenario");
    let t = std::time::Instant::now();
    let (out, _) = c.run().expect("run");
    println!(
        "{} rows in {:.1} ms",
        out.trace.nrows(),
        t.elapsed().as_secs_f64() * 1e3
    );
}
