//! `etcoop-replay SCENARIO OUT.rrd [--set KEY=VALUE]...`: run a spatial scenario (built-in name
//! or TOML path, overrides as for `etcoop run`) and write its replay for the rerun viewer
//! (`rerun OUT.rrd`, rerun 0.36; application id `etcoop-NAME`). Exit 2 on bad input or a
//! non-spatial scenario, 3 if the run diverges.
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut pos = Vec::new();
    let mut sets = Vec::new();
    let mut it = args.into_iter();
    while let Some(a) = it.next() {
        if a == "--set" {
            match it.next() {
                Some(v) => sets.push(v),
                None => return usage("--set needs KEY=VALUE"),
            }
        } else if a == "-h" || a == "--help" {
            println!("usage: etcoop-replay SCENARIO OUT.rrd [--set KEY=VALUE]...");
            return ExitCode::SUCCESS;
        } else {
            pos.push(a);
        }
    }
    let [scenario, out] = match <[String; 2]>::try_from(pos) {
        Ok(p) => p,
        Err(_) => return usage("expected SCENARIO and OUT.rrd"),
    };
    let c = match etcoop_scenario::load(&scenario, &sets) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let Some(sp) = &c.spatial else {
        eprintln!("error: {scenario}: not a spatial scenario (the replay draws 3-D arms)");
        return ExitCode::from(2);
    };
    let (run, _) = match c.run() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if run.summary.diverged {
        eprintln!(
            "error: the run diverged: {}",
            run.summary.divergence_reason.as_deref().unwrap_or("?")
        );
        return ExitCode::from(3);
    }
    let path = std::path::Path::new(&out);
    match etcoop_replay::write_rrd(
        path,
        &format!("etcoop-{}", c.spec.name),
        &sp.model,
        &run.trace,
    ) {
        Ok(s) => {
            println!(
                "{}: {} frames, {} transmissions at {} instants -> {out} ({} bytes)",
                c.spec.name, s.frames, s.events, s.event_rows, s.bytes
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn usage(msg: &str) -> ExitCode {
    eprintln!("error: {msg}\nusage: etcoop-replay SCENARIO OUT.rrd [--set KEY=VALUE]...");
    ExitCode::from(2)
}
