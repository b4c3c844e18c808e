//! `scene.png` of a spatial run (the analogue of the paper's Fig. 18, V-REP scene): an
//! orthographic view of the arms' skeletons at t = 0 and at three later instants, the object's
//! box at the same instants, the desired path (dashed), the path of the object's centre and the
//! centre at every transmission (markers), world axes and a scale bar, and an inset with the
//! paths magnified (a few cm beside arms of a metre). Drawn from the trace and the system only.
use crate::{Result, StudyError};
use etcoop_model::spatial::scene::arm_skeleton;
use etcoop_model::spatial::se3::quat_to_rotation;
use etcoop_model::spatial::SpatialSystem;
use etcoop_report::{scene3d_inset, Camera, Polyline3};
use etcoop_sim::trace::Trace;
use std::path::Path;

const NAN3: [f64; 3] = [f64::NAN; 3];

fn col(trace: &Trace, name: &str) -> Result<usize> {
    trace.col_index(name).ok_or_else(|| StudyError::Data {
        what: "scene.png".into(),
        message: format!("the trace has no column `{name}`"),
    })
}

/// The 12 edges of the object's box at row `r`, NaN-separated.
fn box_edges(trace: &Trace, sys: &SpatialSystem, r: usize, out: &mut Vec<[f64; 3]>) -> Result<()> {
    let row = trace.row(r);
    let p = [
        row[col(trace, "px")?],
        row[col(trace, "py")?],
        row[col(trace, "pz")?],
    ];
    let q = [
        row[col(trace, "quat_w")?],
        row[col(trace, "quat_x")?],
        row[col(trace, "quat_y")?],
        row[col(trace, "quat_z")?],
    ];
    let rm = quat_to_rotation(q);
    let h = sys.object.size.map(|s| 0.5 * s);
    let corner = |i: usize| -> [f64; 3] {
        let l = [
            if i & 1 == 0 { -h[0] } else { h[0] },
            if i & 2 == 0 { -h[1] } else { h[1] },
            if i & 4 == 0 { -h[2] } else { h[2] },
        ];
        let mut w = p;
        for a in 0..3 {
            for b in 0..3 {
                w[a] += rm[(a, b)] * l[b];
            }
        }
        w
    };
    for i in 0..8usize {
        for bit in [1usize, 2, 4] {
            if i & bit == 0 {
                out.extend([corner(i), corner(i | bit), NAN3]);
            }
        }
    }
    Ok(())
}

/// Draw `scene.png` of a spatial run.
pub fn plot_scene(trace: &Trace, sys: &SpatialSystem, title: &str, path: &Path) -> Result<()> {
    let n = trace.nrows();
    if n == 0 {
        return Err(StudyError::Data {
            what: "scene.png".into(),
            message: "empty trace".into(),
        });
    }
    let cp = [col(trace, "px")?, col(trace, "py")?, col(trace, "pz")?];
    let cs = col(trace, "sent")?;
    let instants: Vec<usize> = [0, n / 3, (2 * n) / 3, n - 1].to_vec();
    let mut arms: Vec<Vec<[f64; 3]>> = vec![Vec::new(); sys.n_arms()];
    let mut skel = Vec::new();
    let mut q = Vec::new();
    for (a, arm) in sys.arms.iter().enumerate() {
        let cols = (0..arm.dof())
            .map(|j| col(trace, &format!("q{}_{}", a + 1, j + 1)))
            .collect::<Result<Vec<_>>>()?;
        let mut data = arm.data();
        for &r in &instants {
            let row = trace.row(r);
            q.clear();
            q.extend(cols.iter().map(|&c| row[c]));
            arm_skeleton(arm, &mut data, &q, &mut skel);
            arms[a].extend(skel.iter().map(|v| [v.x, v.y, v.z]));
            arms[a].push(NAN3);
        }
    }
    let mut boxes = Vec::new();
    for &r in &instants {
        box_edges(trace, sys, r, &mut boxes)?;
    }
    let centre = |r: usize| {
        let row = trace.row(r);
        [row[cp[0]], row[cp[1]], row[cp[2]]]
    };
    let travelled: Vec<[f64; 3]> = (0..n).map(centre).collect();
    let mut events = Vec::new();
    for r in 0..n {
        if trace.row(r)[cs] > 0.0 {
            events.extend([centre(r), NAN3]);
        }
    }
    let desired: Vec<[f64; 3]> = match (trace.col_index("pxd"), trace.col_index("pzd")) {
        (Some(x), Some(z)) => {
            let y0 = trace.row(0)[cp[1]];
            (0..n)
                .map(|r| {
                    let row = trace.row(r);
                    [row[x], y0, row[z]]
                })
                .collect()
        }
        _ => Vec::new(),
    };
    let mut items: Vec<Polyline3> = Vec::new();
    for (a, pts) in arms.iter().enumerate() {
        items.push(Polyline3::new(format!("arm {}", a + 1), pts, a, 3).with_markers());
    }
    items.push(Polyline3::new("object (t = 0, T/3, 2T/3, T)", &boxes, 3, 1));
    // The paths are a few cm across beside arms of a metre: shown again magnified in the inset.
    let mut inset = Vec::new();
    if !desired.is_empty() {
        inset.push(items.len());
        items.push(Polyline3::new("desired path", &desired, 6, 2).dashed());
    }
    inset.push(items.len());
    items.push(Polyline3::new("object's centre", &travelled, 5, 2));
    if !events.is_empty() {
        inset.push(items.len());
        items.push(Polyline3::new("transmissions", &events, 4, 1).with_markers());
    }
    let camera = Camera {
        azimuth_deg: -70.0,
        elevation_deg: 20.0,
        ground: Some(
            sys.arms
                .iter()
                .map(|a| a.base.translation.z)
                .fold(f64::INFINITY, f64::min),
        ),
    };
    scene3d_inset(
        path,
        title,
        &items,
        camera,
        (1400, 1100),
        &inset,
        "object's centre, magnified",
    )?;
    Ok(())
}
