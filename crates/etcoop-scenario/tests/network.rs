//! The `[network]` section: every kind parses with TrueTime defaults, validation names the field.
use etcoop_net::{DelayParams, Jitter, WlanParams};
use etcoop_scenario::network::{InterfererDst, NetworkSpec, WlanSpec};

#[derive(serde::Deserialize)]
struct Doc {
    network: NetworkSpec,
}

fn parse(text: &str) -> Result<NetworkSpec, String> {
    let v: toml::Value = toml::from_str(text).map_err(|e| e.to_string())?;
    serde_path_to_error::deserialize::<_, Doc>(v)
        .map(|d| d.network)
        .map_err(|e| format!("{}: {}", e.path(), e.inner()))
}

#[test]
fn every_kind_parses() {
    assert_eq!(
        parse("[network]\nkind = \"ideal\"").unwrap(),
        NetworkSpec::Ideal
    );
    let d = parse(
        "[network]\nkind = \"delay\"\ndelay = 0.002\njitter = { kind = \"uniform\", max = 0.001 }",
    )
    .unwrap();
    assert_eq!(
        d,
        NetworkSpec::Delay(DelayParams {
            delay: 0.002,
            jitter: Jitter::Uniform { max: 0.001 },
            ..Default::default()
        })
    );
    let NetworkSpec::Bernoulli(b) =
        parse("[network]\nkind = \"bernoulli\"\nloss_prob = 0.3").unwrap()
    else {
        panic!()
    };
    assert_eq!(b.loss_prob, 0.3);
    let NetworkSpec::GilbertElliott(g) =
        parse("[network]\nkind = \"gilbert-elliott\"\np_gb = 0.05").unwrap()
    else {
        panic!()
    };
    assert_eq!((g.p_gb, g.p_bg), (0.05, 0.1));
    for n in [
        NetworkSpec::Ideal,
        d,
        NetworkSpec::Bernoulli(b),
        NetworkSpec::GilbertElliott(g),
        NetworkSpec::Wlan(WlanSpec::default()),
    ] {
        assert!(n.validate().is_ok());
        assert!(n.build(7).is_ok());
    }
}

#[test]
fn wlan_defaults_are_truetime_and_interferers_map_to_nodes() {
    let NetworkSpec::Wlan(w) = parse("[network]\nkind = \"wlan\"").unwrap() else {
        panic!()
    };
    assert_eq!(w, WlanSpec::default());
    assert_eq!(w.params, WlanParams::default());
    assert_eq!(
        (
            w.params.data_rate,
            w.params.min_frame_bits,
            w.params.retry_limit
        ),
        (800_000.0, 272, 5)
    );
    assert_eq!((w.controller_pos, w.actuator_pos), ([0.0, 0.0], [5.0, 0.0]));

    let text =
        "[network]\nkind = \"wlan\"\nloss_prob = 0.4\ndata_rate = 1e6\nactuator_pos = [3.0, 1.0]\n\
                [[network.interferers]]\nposition = [1.0, 2.0]\nbw_share = 0.2\n\
                [[network.interferers]]\nposition = [2.0, 2.0]\nbits = 160\ndst = \"actuator\"\n";
    let NetworkSpec::Wlan(w) = parse(text).unwrap() else {
        panic!()
    };
    assert_eq!(
        (w.params.loss_prob, w.params.data_rate, w.params.cw_min),
        (0.4, 1e6, 31)
    );
    assert_eq!(w.actuator_pos, [3.0, 1.0]);
    assert_eq!(w.interferers.len(), 2);
    assert_eq!(
        (
            w.interferers[0].bw_share,
            w.interferers[0].period,
            w.interferers[0].bits
        ),
        (0.2, 1e-3, 80)
    );
    assert_eq!(
        (w.interferers[1].bits, w.interferers[1].dst),
        (160, InterfererDst::Actuator)
    );
    let wlan = w.build(3).unwrap();
    assert_eq!(wlan.node_count(), 4);
    assert_eq!(wlan.positions()[1].x, 3.0);
}

#[test]
fn validation_names_the_field() {
    let e = |t: &str| NetworkSpec::validate(&parse(t).unwrap()).unwrap_err();
    let (f, m) = e("[network]\nkind = \"wlan\"\n[[network.interferers]]\nposition = [1.0, 1.0]\nbw_share = 1.5");
    assert_eq!(f, "network.interferers[0].bw_share");
    assert!(m.contains("1.5"), "{m}");
    let (f, _) = e(
        "[network]\nkind = \"wlan\"\n[[network.interferers]]\nposition = [1.0, 1.0]\n\
                   [[network.interferers]]\nposition = [1.0, 1.0]\nperiod = 0.0",
    );
    assert_eq!(f, "network.interferers[1].period");
    assert_eq!(
        e("[network]\nkind = \"wlan\"\nloss_prob = 2.0").0,
        "network.loss_prob"
    );
    assert_eq!(
        e("[network]\nkind = \"wlan\"\nretry_limit = 5000").0,
        "network.retry_limit"
    );
    assert_eq!(
        e("[network]\nkind = \"bernoulli\"\nloss_prob = -0.1").0,
        "network.loss_prob"
    );
    assert_eq!(
        e("[network]\nkind = \"gilbert-elliott\"\np_bg = 3.0").0,
        "network.p_bg"
    );
    assert_eq!(
        e("[network]\nkind = \"delay\"\ndelay = -1.0").0,
        "network.delay"
    );
    let (f, _) = e("[network]\nkind = \"wlan\"\ncontroller_pos = [nan, 0.0]");
    assert_eq!(f, "network.controller_pos");
}

#[test]
fn parse_errors_name_the_field() {
    let err = parse("[network]\nkind = \"wlan\"\nlos_prob = 0.4").unwrap_err();
    assert!(err.contains("los_prob"), "{err}");
    let err =
        parse("[network]\nkind = \"wlan\"\n[[network.interferers]]\nbw_share = 0.2").unwrap_err();
    assert!(
        err.contains("interferers[0]") && err.contains("position"),
        "{err}"
    );
    let err = parse(
        "[network]\nkind = \"wlan\"\n[[network.interferers]]\nposition = [0.0, 0.0]\nbwshare = 0.2",
    )
    .unwrap_err();
    assert!(
        err.contains("interferers[0]") && err.contains("bwshare"),
        "{err}"
    );
    let err = parse("[network]\nkind = \"token-ring\"").unwrap_err();
    assert!(err.contains("token-ring"), "{err}");
    let err = parse("[network]\nkind = \"bernoulli\"\nburst = 2").unwrap_err();
    assert!(err.contains("burst"), "{err}");
}

#[test]
fn paper_wlan_builtin_loads_and_errors_name_the_field() {
    let c = etcoop_scenario::load("paper-wlan", &[]).unwrap();
    let NetworkSpec::Wlan(w) = &c.spec.network else {
        panic!("paper-wlan must use the wlan kind")
    };
    assert_eq!(w.interferers.len(), 1);
    assert_eq!(w.interferers[0].bw_share, 0.2);
    assert_eq!(w.params.loss_prob, 0.0);
    let e = etcoop_scenario::load("paper-wlan", &["network.interferers.0.bw_share=1.5".into()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("network.interferers[0].bw_share"), "{e}");
    let e = etcoop_scenario::load("paper-wlan", &["network.loss_prob=7".into()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("network.loss_prob"), "{e}");
}

#[test]
fn paper_wlan_keeps_papers_controller_and_trigger() {
    let a = etcoop_scenario::load("paper", &[]).unwrap();
    let b = etcoop_scenario::load("paper-wlan", &[]).unwrap();
    assert_eq!(
        a.spec.controller, b.spec.controller,
        "re-sync scenarios/paper-wlan.toml with paper.toml"
    );
    assert_eq!(
        a.spec.trigger, b.spec.trigger,
        "re-sync scenarios/paper-wlan.toml with paper.toml"
    );
}
