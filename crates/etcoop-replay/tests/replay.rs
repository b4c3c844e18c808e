//! The replay round trip: a short `paper-3d` run (the proposed 3-D ET law) written as a `.rrd`
//! with rerun's encoder and loaded back with rerun's own decoder and chunk layer (the viewer's
//! ingestion path). Checked against the trace it came from: the application id, the timeline
//! and its range, every moving entity with one row per trace row and the right archetype, the
//! object's centre and both arms' joint points row by row, the static desired path, the
//! triggering instants (`events`, `world/events`, `plots/inter_event_s`) at exactly the rows
//! with a transmission, the transmission count and the error scalars; two writes of the same
//! run are the same bytes, in one process and in two runs of the `etcoop-replay` binary; bad
//! inputs (and a truncated file) are typed errors.
use etcoop_model::spatial::scene::arm_skeleton;
use etcoop_replay::{read_rrd, write_rrd, ReplayError, RrdContents, TIMELINE};

fn run(duration: f64) -> (etcoop_scenario::compile::Compiled, etcoop_sim::RunOutput) {
    let c = etcoop_scenario::load("paper-3d", &[format!("duration={duration}")]).expect("paper-3d");
    let (out, _) = c.run().expect("run");
    assert!(!out.summary.diverged);
    (c, out)
}

fn tmp(tag: &str) -> std::path::PathBuf {
    let dir =
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("etcoop-replay-{tag}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn close(a: [f32; 3], b: [f64; 3], what: &str) {
    for k in 0..3 {
        assert!(
            (f64::from(a[k]) - b[k]).abs() < 1e-5,
            "{what}: {a:?} vs {b:?}"
        );
    }
}

fn col(out: &etcoop_sim::RunOutput, name: &str) -> Vec<f64> {
    out.trace
        .column(name)
        .unwrap_or_else(|| panic!("trace column {name}"))
}

#[test]
fn rrd_round_trip_holds_arms_object_path_and_events() {
    let (c, out) = run(1.0);
    let sys = &c.spatial.as_ref().expect("spatial").model;
    let dir = tmp("rt");
    let path = dir.join("paper-3d.rrd");
    let stats = write_rrd(&path, "etcoop-paper-3d", sys, &out.trace).expect("write");
    let rows = out.trace.nrows();
    let t = col(&out, "t");
    let sent = col(&out, "sent");
    let event_t: Vec<f64> = t
        .iter()
        .zip(&sent)
        .filter(|(_, s)| **s > 0.0)
        .map(|(t, _)| *t)
        .collect();
    assert_eq!(stats.frames, rows);
    assert_eq!(stats.events, sent.iter().sum::<f64>() as usize);
    assert_eq!(stats.event_rows, event_t.len());
    assert!(
        event_t.len() >= 2 && event_t.len() < rows,
        "events {} of {rows} rows",
        event_t.len()
    );
    assert_eq!(stats.bytes as u64, std::fs::metadata(&path).unwrap().len());

    let r: RrdContents = read_rrd(&path).expect("read back");
    println!(
        "{}: {} bytes, {} messages, {} entities, time {:?}, {} triggering instants",
        path.display(),
        stats.bytes,
        r.messages,
        r.entities.len(),
        r.time_range,
        r.rows_of("events")
    );
    assert_eq!(r.application, "etcoop-paper-3d");
    assert_eq!(
        r.timelines.iter().map(String::as_str).collect::<Vec<_>>(),
        [TIMELINE]
    );
    let (lo, hi) = r.time_range.expect("time range");
    assert!(
        lo.abs() < 1e-9 && (hi - 1.0).abs() < 1e-9,
        "time {lo}..{hi}"
    );
    for (e, arch) in [
        ("world/arm1", "LineStrips3D"),
        ("world/arm2", "LineStrips3D"),
        ("world/arm1/joints", "Points3D"),
        ("world/arm2/joints", "Points3D"),
        ("world/object", "Boxes3D"),
        ("world/object_path", "LineStrips3D"),
        ("world/desired", "Points3D"),
        ("plots/error/px", "Scalars"),
        ("plots/error/pz", "Scalars"),
        ("plots/error/phi", "Scalars"),
        ("plots/transmissions", "Scalars"),
    ] {
        let ent = r.entity(e).unwrap_or_else(|| panic!("no entity {e}"));
        assert_eq!(ent.rows.len(), rows, "{e}");
        assert!(
            ent.archetypes.contains(&format!("rerun.archetypes.{arch}")),
            "{e}: {:?}",
            ent.archetypes
        );
        for (k, row) in ent.rows.iter().enumerate() {
            assert!(
                (row.time.expect("temporal") - t[k]).abs() < 1e-9,
                "{e} row {k}"
            );
        }
    }
    // The object's centre, row by row.
    let (px, py, pz) = (col(&out, "px"), col(&out, "py"), col(&out, "pz"));
    for (k, row) in r.entity("world/object").unwrap().rows.iter().enumerate() {
        assert_eq!(row.points.len(), 1);
        close(row.points[0], [px[k], py[k], pz[k]], "object centre");
    }
    // Both arms: the skeleton (base, joints, tool point) from the trace's joint angles.
    for (a, arm) in sys.arms.iter().enumerate() {
        let q: Vec<Vec<f64>> = (0..arm.dof())
            .map(|j| col(&out, &format!("q{}_{}", a + 1, j + 1)))
            .collect();
        let mut data = arm.data();
        let mut sk = Vec::new();
        let links = r.entity(&format!("world/arm{}", a + 1)).unwrap();
        let joints = r.entity(&format!("world/arm{}/joints", a + 1)).unwrap();
        for k in [0, rows / 2, rows - 1] {
            let qk: Vec<f64> = q.iter().map(|c| c[k]).collect();
            arm_skeleton(arm, &mut data, &qk, &mut sk);
            assert_eq!(links.rows[k].points.len(), sk.len(), "arm {a} row {k}");
            assert_eq!(joints.rows[k].points.len(), sk.len() - 2);
            for (p, s) in links.rows[k].points.iter().zip(&sk) {
                close(*p, [s.x, s.y, s.z], "arm point");
            }
        }
        // The arms move.
        assert_ne!(links.rows[0].points, links.rows[rows - 1].points);
    }
    // The desired path: static, one point per row.
    let dp = r.entity("world/desired_path").unwrap();
    assert_eq!(dp.rows.len(), 1);
    assert_eq!(dp.rows[0].time, None);
    assert_eq!(dp.rows[0].points.len(), rows);
    let (pxd, pzd) = (col(&out, "pxd"), col(&out, "pzd"));
    for (k, p) in dp.rows[0].points.iter().enumerate() {
        close(*p, [pxd[k], py[0], pzd[k]], "desired path");
    }
    // The triggering instants: exactly the rows with a transmission.
    for e in ["events", "world/events"] {
        let times: Vec<f64> = r
            .entity(e)
            .unwrap()
            .rows
            .iter()
            .map(|x| x.time.unwrap())
            .collect();
        assert_eq!(times.len(), event_t.len(), "{e}");
        for (a, b) in times.iter().zip(&event_t) {
            assert!((a - b).abs() < 1e-9, "{e}: {a} vs {b}");
        }
    }
    let texts = &r.entity("events").unwrap().rows;
    assert!(texts[0].texts[0].starts_with("transmission"));
    let gaps: Vec<f64> = r
        .entity("plots/inter_event_s")
        .unwrap()
        .rows
        .iter()
        .map(|x| x.scalars[0])
        .collect();
    assert_eq!(gaps.len(), event_t.len() - 1);
    for (g, w) in gaps.iter().zip(event_t.windows(2)) {
        assert!((g - (w[1] - w[0])).abs() < 1e-9);
    }
    let count = &r.entity("plots/transmissions").unwrap().rows;
    assert_eq!(count[rows - 1].scalars, [stats.events as f64]);
    let epx = col(&out, "epx");
    for (k, row) in r.entity("plots/error/px").unwrap().rows.iter().enumerate() {
        assert!((row.scalars[0] - 1e3 * epx[k]).abs() < 1e-9);
    }

    // Same run, same bytes (the footer's schema is written in a fixed order: `encode` in
    // src/lib.rs), hence the same recording.
    let again = dir.join("again.rrd");
    let s2 = write_rrd(&again, "etcoop-paper-3d", sys, &out.trace).expect("write again");
    assert_eq!(s2, stats);
    assert!(
        std::fs::read(&again).unwrap() == std::fs::read(&path).unwrap(),
        "two writes of the same run differ"
    );
    assert_eq!(read_rrd(&again).expect("read again"), r);
    std::fs::remove_dir_all(&dir).ok();
}

/// Same scenario and overrides, same bytes: two separate processes (the `etcoop-replay`
/// binary, run twice) write identical files, and they are the bytes the library writes here.
#[test]
fn rrd_bytes_are_identical_across_processes() {
    let dir = tmp("det");
    let bin = env!("CARGO_BIN_EXE_etcoop-replay");
    let files: Vec<Vec<u8>> = (0..2)
        .map(|k| {
            let p = dir.join(format!("run{k}.rrd"));
            let o = std::process::Command::new(bin)
                .args(["paper-3d", p.to_str().unwrap(), "--set", "duration=0.3"])
                .output()
                .expect("run etcoop-replay");
            assert!(
                o.status.success(),
                "etcoop-replay: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            std::fs::read(&p).unwrap()
        })
        .collect();
    assert!(
        files[0] == files[1],
        "two processes wrote different files ({} and {} bytes)",
        files[0].len(),
        files[1].len()
    );
    let (c, out) = run(0.3);
    let here = dir.join("here.rrd");
    write_rrd(
        &here,
        "etcoop-paper-3d",
        &c.spatial.as_ref().unwrap().model,
        &out.trace,
    )
    .unwrap();
    assert!(std::fs::read(&here).unwrap() == files[0]);
    let r = read_rrd(&here).expect("read back");
    assert_eq!(r.rows_of("world/object"), out.trace.nrows());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_inputs_are_typed_errors() {
    let (c, out) = run(0.1);
    let sys = &c.spatial.as_ref().unwrap().model;
    let dir = tmp("bad");
    // A planar trace has no quaternion columns.
    let planar = etcoop_scenario::load("paper", &["duration=0.02".into()]).unwrap();
    let (pout, _) = planar.run().unwrap();
    match write_rrd(&dir.join("x.rrd"), "x", sys, &pout.trace) {
        Err(ReplayError::MissingColumn(c)) => assert!(!c.is_empty()),
        other => panic!("{other:?}"),
    }
    // An empty application id is refused by rerun.
    assert!(matches!(
        write_rrd(&dir.join("y.rrd"), "", sys, &out.trace),
        Err(ReplayError::Mismatch(_))
    ));
    // A directory that does not exist.
    assert!(matches!(
        write_rrd(&dir.join("no/such/dir/z.rrd"), "z", sys, &out.trace),
        Err(ReplayError::Write { .. })
    ));
    // Not a recording.
    let junk = dir.join("junk.rrd");
    std::fs::write(&junk, b"not an rrd file").unwrap();
    assert!(matches!(read_rrd(&junk), Err(ReplayError::Read { .. })));
    assert!(matches!(
        read_rrd(&dir.join("missing.rrd")),
        Err(ReplayError::Read { .. })
    ));
    // A truncated recording.
    let good = dir.join("good.rrd");
    write_rrd(&good, "good", sys, &out.trace).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let cut = dir.join("cut.rrd");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    assert!(matches!(read_rrd(&cut), Err(ReplayError::Read { .. })));
    std::fs::remove_dir_all(&dir).ok();
}
