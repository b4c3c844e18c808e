//! Model validation: every out-of-range parameter gives `ModelError::InvalidParameter` naming the
//! offending field by its path; valid models (presets, random) pass.
mod common;

use common::*;
use etcoop_model::presets::paper_system;
use etcoop_model::{ModelError, SystemModel};

fn field_of(sys: &SystemModel) -> (String, f64) {
    match sys.validate() {
        Err(ModelError::InvalidParameter { field, value, .. }) => (field, value),
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn valid_models_pass() {
    paper_system().validate().unwrap();
    let mut rng = Rng::new(1);
    for _ in 0..CASES {
        random_arm_any(&mut rng).validate("arms[0]").unwrap();
    }
}

#[test]
fn invalid_parameters_name_their_field() {
    let mut s = paper_system();
    s.arms[0].links[1].mass = -1.0;
    assert_eq!(field_of(&s), ("arms[0].links[1].mass".into(), -1.0));

    let mut s = paper_system();
    s.arms[1].links[0].length = 0.0;
    assert_eq!(field_of(&s), ("arms[1].links[0].length".into(), 0.0));

    let mut s = paper_system();
    s.arms[0].links[2].inertia = f64::NAN;
    let (f, v) = field_of(&s);
    assert_eq!(f, "arms[0].links[2].inertia");
    assert!(v.is_nan());

    let mut s = paper_system();
    s.arms[1].links[2].inertia = -0.1;
    assert_eq!(field_of(&s).0, "arms[1].links[2].inertia");

    let mut s = paper_system();
    s.arms[0].links[0].gear_ratio = 0.0;
    assert_eq!(field_of(&s).0, "arms[0].links[0].gear_ratio");

    let mut s = paper_system();
    s.arms[0].links[0].rotor_inertia = -1e-6;
    assert_eq!(field_of(&s).0, "arms[0].links[0].rotor_inertia");

    let mut s = paper_system();
    s.arms[1].links[1].friction = -0.5;
    assert_eq!(field_of(&s).0, "arms[1].links[1].friction");

    let mut s = paper_system();
    s.arms[0].links[1].com[1] = f64::INFINITY;
    assert_eq!(field_of(&s).0, "arms[0].links[1].com[1]");

    let mut s = paper_system();
    s.arms[1].base[1] = f64::NAN;
    assert_eq!(field_of(&s).0, "arms[1].base[1]");

    let mut s = paper_system();
    s.arms[1].base_angle = f64::NAN;
    assert_eq!(field_of(&s).0, "arms[1].base_angle");

    let mut s = paper_system();
    s.arms[0].tool_angle = f64::INFINITY;
    assert_eq!(field_of(&s).0, "arms[0].tool_angle");

    let mut s = paper_system();
    s.arms[0].tool_offset[0] = f64::NAN;
    assert_eq!(field_of(&s).0, "arms[0].tool_offset[0]");

    let mut s = paper_system();
    s.object.mass = -5.0;
    assert_eq!(field_of(&s), ("object.mass".into(), -5.0));

    let mut s = paper_system();
    s.object.inertia = 0.0;
    assert_eq!(field_of(&s).0, "object.inertia");

    let mut s = paper_system();
    s.gravity = -9.8;
    assert_eq!(field_of(&s).0, "gravity");

    let mut s = paper_system();
    s.arms[0].links.clear();
    assert_eq!(field_of(&s).0, "arms[0].links");

    let mut s = paper_system();
    s.grasps.pop();
    assert_eq!(field_of(&s).0, "arms");

    // The message carries field, reason and value.
    let mut s = paper_system();
    s.arms[0].links[1].mass = -1.0;
    let msg = s.validate().unwrap_err().to_string();
    assert_eq!(msg, "arms[0].links[1].mass: must be positive, got -1");
}
