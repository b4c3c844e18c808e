//! URDF files named by `arms[].urdf` are untrusted input: every number the importer reads is
//! made bad in turn (NaN, 1e300, −1) and the error must name `arms[0].urdf`, the file and the
//! link or joint (never a model-internal path such as `arms[0].bodies[1].inertia`); a deep file
//! and a device are refused by their limits, the read bounded whatever the file is.
use etcoop_model::spatial::presets::scorbot_er_vplus;
use etcoop_model::spatial::se3::Pose;
use etcoop_model::spatial::urdf::spatial_arm_to_urdf;
use std::path::PathBuf;

fn dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("etcoop-urdf-files");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `paper-3d` with its first arm read from `path`; the error text, or `None` if it compiled.
fn load(path: &str) -> Option<String> {
    let set = format!(
        "arms.0={{urdf=\"{path}\",base_position=[0.0,0.0,0.0],grasp={{position=[-0.75,0.0,0.0]}}}}"
    );
    etcoop_scenario::load("paper-3d", &[set])
        .err()
        .map(|e| e.to_string())
}

/// Byte ranges of the values of numeric attributes (`name="1 2 3"`) and comment armatures.
fn numbers(text: &str) -> Vec<(String, std::ops::Range<usize>)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(k) = text[i..].find("=\"") {
        let start = i + k + 2;
        let end = start + text[start..].find('"').unwrap();
        let name_start = text[..i + k]
            .rfind(|c: char| c.is_whitespace())
            .map_or(0, |s| s + 1);
        let name = &text[name_start..i + k];
        // (`version` is the XML declaration's.)
        if name != "version"
            && !text[start..end].is_empty()
            && b[start..end]
                .iter()
                .all(|c| c.is_ascii_digit() || b"-+.e ".contains(c))
        {
            // The first number of the value.
            let first = text[start..end].find(' ').map_or(end, |s| start + s);
            out.push((name.to_string(), start..first));
        }
        i = end + 1;
    }
    let mut i = 0;
    while let Some(k) = text[i..].find("kg m^2") {
        let end = i + k;
        let start = text[..end].rfind(": ").unwrap() + 2;
        out.push((
            "armature".into(),
            start..text[start..end].trim_end().len() + start,
        ));
        i = end + 1;
    }
    out
}

#[test]
fn every_urdf_number_is_checked_and_named_after_the_file() {
    let d = dir();
    let arm = scorbot_er_vplus("arm1", Pose::identity());
    let text = spatial_arm_to_urdf(&arm);
    let good = d.join("good.urdf");
    std::fs::write(&good, &text).unwrap();
    // The exported arm imports (the scenario may still refuse the start pose it gives).
    let imported = |e: &Option<String>| {
        !e.as_ref()
            .is_some_and(|e| e.contains("field `arms[0].urdf`"))
    };
    assert!(
        imported(&load(good.to_str().unwrap())),
        "the exported arm imports"
    );
    let nums = numbers(&text);
    assert!(nums.len() > 60, "{}", nums.len());
    let path = d.join("bad.urdf");
    let p = path.to_str().unwrap();
    let (mut rejected, mut accepted) = (0, Vec::new());
    for (name, range) in &nums {
        for bad in ["nan", "1e300", "-1"] {
            let mut t = text.clone();
            t.replace_range(range.clone(), bad);
            std::fs::write(&path, &t).unwrap();
            let got = load(p);
            if let Some(e) = &got {
                assert!(
                    !e.contains("bodies[") && !e.contains("(model)"),
                    "{name}={bad}: internal path in {e}"
                );
            }
            match got.filter(|e| e.contains("field `arms[0].urdf`")) {
                Some(e) => {
                    rejected += 1;
                    assert!(!e.contains('\n'), "{name}={bad}: {e}");
                    assert!(
                        e.contains("arms[0].urdf") && e.contains(p),
                        "{name}={bad}: {e}"
                    );
                    assert!(
                        !e.contains("bodies[") && !e.contains("(model)"),
                        "{name}={bad}: internal path in {e}"
                    );
                    if bad != "-1" {
                        assert!(
                            e.contains("link `") || e.contains("joint `"),
                            "{name}={bad}: no link or joint named in {e}"
                        );
                        assert!(e.contains(name.as_str()), "{name}={bad}: {e}");
                    }
                }
                None => {
                    // Only signed coordinates may be negative, and no NaN or 1e300 passes.
                    assert_eq!(bad, "-1", "{name}={bad} accepted");
                    accepted.push(name.clone());
                }
            }
        }
    }
    eprintln!(
        "{} numbers, {rejected} bad values rejected, -1 accepted for {accepted:?}",
        nums.len()
    );
    for a in &accepted {
        assert!(
            ["xyz", "rpy", "lower", "upper", "ixy", "ixz", "iyz"].contains(&a.as_str()),
            "-1 accepted for {a}"
        );
    }
}

#[test]
fn deep_and_endless_urdf_files_are_refused_by_their_limits() {
    let d = dir();
    let deep = d.join("deep.urdf");
    std::fs::write(
        &deep,
        format!(
            "<robot name=\"r\">{}{}</robot>",
            "<x>".repeat(20_000),
            "</x>".repeat(20_000)
        ),
    )
    .unwrap();
    let p = deep.to_str().unwrap();
    let e = load(p).unwrap();
    assert!(
        e.contains("arms[0].urdf") && e.contains(p) && e.contains("nest deeper than"),
        "{e}"
    );
    let t0 = std::time::Instant::now();
    let e = load("/dev/zero").unwrap();
    assert!(
        e.contains("arms[0].urdf") && e.contains("/dev/zero") && e.contains("size limit"),
        "{e}"
    );
    assert!(t0.elapsed().as_secs() < 20, "{:?}", t0.elapsed());
    let e = load(d.to_str().unwrap()).unwrap();
    assert!(
        e.contains("arms[0].urdf") && e.contains("cannot read"),
        "{e}"
    );
    let bin = d.join("binary.urdf");
    std::fs::write(&bin, b"<robot name=\"\xff\"/>").unwrap();
    let e = load(bin.to_str().unwrap()).unwrap();
    assert!(e.contains("arms[0].urdf") && e.contains("not UTF-8"), "{e}");
}
