//! The `[kernels]` section: defaults, validation with field paths, and the `paper-truetime`
//! built-in kept in sync with `paper-wlan`.
use etcoop_scenario::load;
use etcoop_sim::kernels::{Activation, ExecTime, Policy};

fn err(name: &str, sets: &[&str]) -> String {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    match load(name, &sets) {
        Ok(_) => panic!("{sets:?} should be rejected"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn paper_truetime_is_paper_wlan_plus_kernels() {
    let a = load("paper-wlan", &[]).unwrap();
    let mut b = load("paper-truetime", &[]).unwrap();
    assert!(b.spec.kernels.is_some());
    b.spec.kernels = None;
    b.spec.name = a.spec.name.clone();
    b.spec.description = a.spec.description.clone();
    assert_eq!(
        a.spec, b.spec,
        "re-sync scenarios/paper-truetime.toml with paper-wlan.toml"
    );
}

#[test]
fn defaults_fill_in_the_paper_setup() {
    let c = load("paper", &["kernels={}".into()]).unwrap();
    let k = c.run.kernels.as_ref().unwrap();
    let s = &k.sensor.tasks[0];
    assert_eq!(
        s.activation,
        Activation::Periodic {
            period: 0.01,
            offset: 0.0
        }
    );
    assert_eq!((s.deadline, s.priority), (0.01, 1));
    assert_eq!(s.exec, ExecTime::Constant(0.0));
    assert_eq!(k.controller.tasks[0].activation, Activation::Event);
    assert_eq!(k.actuator.tasks[0].activation, Activation::Event);
    assert_eq!(k.controller.policy, Policy::Fp);
    assert_eq!(k.wire_delay, 0.0);
    let t = load("paper-truetime", &[]).unwrap();
    let k = t.run.kernels.as_ref().unwrap();
    assert_eq!(k.controller.tasks[0].exec, ExecTime::Constant(1e-3));
}

#[test]
fn bad_kernel_fields_are_named() {
    for (sets, needles) in [
        (
            &["kernels.controller.exec.value=-1"][..],
            &["kernels.controller.exec.value", "non-negative", "-1"][..],
        ),
        (
            &["kernels.sensor.activation=\"event\""],
            &["kernels.sensor.activation", "periodic"],
        ),
        (
            &["kernels.controller.period=0.01"],
            &["kernels.controller.period", "only for activation"],
        ),
        (
            &["kernels.sensor.period=0"],
            &["kernels.sensor.period", "positive", "0"],
        ),
        (
            &["kernels.actuator.exec={kind=\"uniform\",min=0.002,max=0.001}"],
            &["kernels.actuator.exec.max", ">= min"],
        ),
        (
            &["kernels.sensor.exec={kind=\"measured\"}"],
            &["kernels.sensor.exec.kind", "controller"],
        ),
        (
            &["kernels.controller.exec={kind=\"gamma\"}"],
            &["kernels.controller.exec", "gamma"],
        ),
        (
            &["kernels.controller.load=[{name=\"a\",period=-1,priority=1,exec={kind=\"constant\",value=0}}]"],
            &["kernels.controller.load[0].period", "positive"],
        ),
        (
            &["kernels.controller.load=[{name=\"controller\",period=1,priority=1,exec={kind=\"constant\",value=0}}]"],
            &["kernels.controller.load[0].name", "unique"],
        ),
        (
            &["kernels.controller.scheduler=\"rr\""],
            &["kernels.controller.scheduler", "rr"],
        ),
        (&["kernels.wire_delay=-0.1"], &["kernels.wire_delay", "non-negative"]),
        (
            &["sensors.link=network", "kernels.wire_delay=0.001"],
            &["kernels.wire_delay", "dedicated"],
        ),
        (
            &["trigger_evaluation=continuous"],
            &["trigger_evaluation", "periodic", "kernels"],
        ),
        (&["kernels.cpu=2"], &["kernels", "cpu"]),
        (
            &["kernels.controller.load=[{name=\"a\",period=1e-9,priority=1,exec={kind=\"constant\",value=0}}]"],
            &["kernels.controller.load[0].period", "releases"],
        ),
        (
            &["kernels.controller.load=[{name=\"a\",period=5e-6,priority=1,exec={kind=\"constant\",value=0}},{name=\"b\",period=5e-6,priority=1,exec={kind=\"constant\",value=0}}]"],
            &["kernels", "releases", "2e6"],
        ),
        (
            &["kernels.actuator.exec={kind=\"constant\",value=0,scale=2}"],
            &["kernels.actuator.exec.scale", "unknown field"],
        ),
    ] {
        let e = err("paper-truetime", sets);
        for n in needles {
            assert!(e.contains(n), "{sets:?}: `{e}` lacks `{n}`");
        }
        assert!(!e.contains('\n'), "one line: {e}");
    }
}
