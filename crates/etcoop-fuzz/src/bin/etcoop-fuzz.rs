//! `etcoop-fuzz TARGET [--execs N] [--seed S]`: the long fuzz run of one target (or `all`).
//! Prints executions, time and crashes; a crash's minimal input goes to `artifacts/TARGET/`
//! and the exit code is 1.
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut execs: u32 = 1_000_000;
    let mut seed: u64 = 1;
    let mut names = Vec::new();
    let mut i = 0;
    while i < args.len() {
        let val = |i: usize| args.get(i + 1).cloned().unwrap_or_default();
        match args[i].as_str() {
            "--execs" => {
                execs = val(i).parse().unwrap_or(execs);
                i += 1;
            }
            "--seed" => {
                seed = val(i).parse().unwrap_or(seed);
                i += 1;
            }
            "-h" | "--help" => {
                let all: Vec<&str> = etcoop_fuzz::targets::ALL.iter().map(|t| t.name).collect();
                println!(
                    "usage: etcoop-fuzz TARGET|all [--execs N] [--seed S]; targets: {}",
                    all.join(", ")
                );
                return ExitCode::SUCCESS;
            }
            n => names.push(n.to_string()),
        }
        i += 1;
    }
    if names.is_empty() || names.iter().any(|n| n == "all") {
        names = etcoop_fuzz::targets::ALL
            .iter()
            .map(|t| t.name.to_string())
            .collect();
    }
    let mut failed = false;
    for n in &names {
        let Some(t) = etcoop_fuzz::targets::by_name(n) else {
            eprintln!("error: unknown target `{n}`");
            return ExitCode::from(2);
        };
        let r = etcoop_fuzz::fuzz(t, execs, seed);
        println!(
            "{}: {} executions in {:.1} s ({:.0}/s) from {} seeds, seed {seed}: {} accepted, {} crashes",
            r.target,
            r.execs,
            r.seconds,
            r.execs as f64 / r.seconds.max(1e-9),
            r.seeds,
            r.accepted,
            r.crashes
        );
        if let Some((input, why)) = &r.crash {
            failed = true;
            let p = etcoop_fuzz::save_artifact(t.name, input);
            println!(
                "  crash: {why}\n  input: {:?}\n  saved: {p:?}",
                String::from_utf8_lossy(input)
            );
        }
    }
    if failed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}
