//! The engines of `plant.engine` in a build with the cargo feature `rapier` (this crate's tests
//! turn it on): the `[plant.rapier]` defaults of the scenario format are the engine's own
//! options, `ENGINES` lists both, a spatial scenario on rapier compiles into the loop's engine
//! variant with the options it names, and the exact engine stays the unboxed spatial plant.
use etcoop_scenario::spatial::ENGINES;
use etcoop_scenario::spec::{RapierSpec, RapierWeld};

#[test]
fn plant_rapier_defaults_are_the_engines() {
    let s = RapierSpec::default();
    let o = etcoop_rapier::RapierOptions::default();
    assert_eq!(
        (s.dt, s.solver_iterations, s.pgs_iterations),
        (o.dt, o.solver_iterations, o.pgs_iterations)
    );
    assert_eq!(s.weld, RapierWeld::Multibody);
    assert_eq!(o.weld, etcoop_rapier::Weld::Multibody);
}

#[test]
fn a_rapier_scenario_runs_on_the_engine() {
    assert_eq!(ENGINES, ["exact", "rapier"]);
    let sets = |e: &str| vec![format!("plant.engine={e}"), "plant.rapier.dt=0.0005".into()];
    let c = etcoop_scenario::load("paper-3d-passive", &sets("rapier")).unwrap();
    let opts = c.spatial.as_ref().unwrap().rapier.clone().unwrap();
    assert_eq!(opts.dt, 0.0005);
    let p = c.plant_kind();
    assert_eq!(p.engine_name(), "rapier");
    assert!(p.engine().is_some() && p.spatial().is_some() && p.planar().is_none());
    let c = etcoop_scenario::load("paper-3d-passive", &[]).unwrap();
    let p = c.plant_kind();
    assert_eq!(p.engine_name(), "exact");
    assert!(p.engine().is_none());
    assert!(matches!(p, etcoop_sim::plant_kind::PlantKind::Spatial(_)));
    // `[plant.rapier]` without the engine is still refused at its own path.
    let e = etcoop_scenario::load("paper-3d-passive", &["plant.rapier.dt=0.0005".into()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("field `plant.rapier`"), "{e}");
}
