use super::*;
use crate::params::test_config::Demo;

fn state() -> (ParameterState<Demo>, watch::Receiver<Demo>) {
    let parameters = Parameters::defaults(Demo::default().declare());
    let (tx, rx) = watch::channel(Demo::default());
    (
        ParameterState::new("/cdpm/demo", parameters, tx, RosClock::new(false)),
        rx,
    )
}

fn change(name: &str, value: ParamValue) -> raw::Parameter {
    raw::Parameter {
        name: name.to_owned(),
        value: WireValue::from(value).into(),
    }
}

#[test]
fn a_live_parameter_changes_and_the_config_follows() {
    let (state, config) = state();
    let results = state.set(&[change("rate_hz", ParamValue::Double(250.0))]);
    assert!(results[0].successful, "{}", results[0].reason);
    assert_eq!(config.borrow().rate_hz, 250.0);
    assert_eq!(state.get(&["rate_hz".into()])[0].double_value, 250.0);
}

#[test]
fn fixed_unknown_and_bad_values_are_refused_with_the_reason() {
    let (state, config) = state();
    let results = state.set(&[
        change("mode", ParamValue::String("realtime".into())),
        change("speed", ParamValue::Double(1.0)),
        change("rate_hz", ParamValue::Double(5000.0)),
        change("rate_hz", ParamValue::String("fast".into())),
    ]);
    let reasons: Vec<&str> = results.iter().map(|r| r.reason.as_str()).collect();
    assert_eq!(
        reasons,
        [
            "parameter 'mode' is fixed while /cdpm/demo runs; set it at start (-p or --params-file)",
            "parameter 'speed' is not declared by /cdpm/demo",
            "parameter service: parameter 'rate_hz': 5000 is outside [0.1, 2000]",
            "parameter service: parameter 'rate_hz': expected double, got string",
        ]
    );
    assert!(results.iter().all(|r| !r.successful));
    assert_eq!(*config.borrow(), Demo::default(), "nothing changed");
}

#[test]
fn the_whole_config_is_rebuilt_so_relations_between_parameters_hold() {
    let parameters = {
        let mut p = Parameters::defaults(Demo::default().declare());
        p.set("-p", "/d", "mode", ParamValue::String("realtime".into()))
            .unwrap();
        p
    };
    let (tx, _rx) = watch::channel(Demo::default());
    let state = ParameterState::new("/d", parameters, tx, RosClock::new(false));
    let result = state.set(&[change("rate_hz", ParamValue::Double(1500.0))]);
    assert_eq!(
        result[0].reason,
        "config: parameter 'rate_hz': realtime mode runs at most 1000 Hz, not 1500"
    );
}

#[test]
fn a_live_change_the_config_refuses_changes_neither_config_nor_values() {
    let (state, config) = state();
    let result = state.set(&[change("rate_hz", ParamValue::Double(4.0))]);
    assert!(!result[0].successful);
    assert_eq!(
        result[0].reason,
        "config: parameter 'rate_hz': a live change at most halves it, not 10 to 4"
    );
    let result = state.set_atomically(&[
        change("use_sim_time", ParamValue::Bool(true)),
        change("rate_hz", ParamValue::Double(4.0)),
    ]);
    assert_eq!(
        result.reason,
        "config: parameter 'rate_hz': a live change at most halves it, not 10 to 4"
    );
    assert_eq!(*config.borrow(), Demo::default(), "the config is as it was");
    assert_eq!(state.get(&["rate_hz".into()])[0].double_value, 10.0);
    assert!(!state.get(&["use_sim_time".into()])[0].boolean_value);
    assert!(!state.clock.uses_sim_time());
}

#[test]
fn a_live_change_is_checked_against_the_config_running_then() {
    let (state, config) = state();
    let results = state.set(&[
        change("rate_hz", ParamValue::Double(6.0)),
        change("rate_hz", ParamValue::Double(4.0)),
    ]);
    assert!(results.iter().all(|r| r.successful), "{results:?}");
    assert_eq!(config.borrow().rate_hz, 4.0, "4 is more than half of 6");
    assert_eq!(state.get(&["rate_hz".into()])[0].double_value, 4.0);
}

#[test]
fn atomic_sets_apply_all_or_nothing() {
    let (state, config) = state();
    let result = state.set_atomically(&[
        change("rate_hz", ParamValue::Double(20.0)),
        change("io.retries", ParamValue::Integer(4)),
    ]);
    assert!(!result.successful);
    assert_eq!(
        config.borrow().rate_hz,
        10.0,
        "the good change was not applied either"
    );
    let result = state.set_atomically(&[
        change("rate_hz", ParamValue::Double(20.0)),
        change("use_sim_time", ParamValue::Bool(true)),
    ]);
    assert!(result.successful, "{}", result.reason);
    assert_eq!(config.borrow().rate_hz, 20.0);
    assert!(state.clock.uses_sim_time());
}

#[test]
fn describe_reports_description_range_choices_and_read_only() {
    let (state, _) = state();
    let names = ["rate_hz", "mode", "io.retries", "use_sim_time"].map(String::from);
    let d = state.describe(&names);
    assert_eq!(
        (d[0].description.as_str(), d[0].read_only),
        ("tick rate, Hz", false)
    );
    assert_eq!(
        (
            d[0].floating_point_range[0].from_value,
            d[0].floating_point_range[0].to_value
        ),
        (0.1, 2000.0)
    );
    assert_eq!(d[1].additional_constraints, "one of: lockstep, realtime");
    assert!(d[1].read_only);
    assert_eq!(
        (
            d[2].integer_range[0].from_value,
            d[2].integer_range[0].to_value
        ),
        (0, 10)
    );
    assert_eq!(d[2].r#type, raw::ParameterType::INTEGER);
    assert!(!d[3].read_only, "use_sim_time may change live");
    assert_eq!(state.types(&names), [3, 4, 2, 1]);
    let with_unknown = ["rate_hz".to_owned(), "nope".to_owned()];
    assert!(
        state.describe(&with_unknown).is_empty(),
        "as rclcpp: nothing for an undeclared name"
    );
    assert!(state.get(&with_unknown).is_empty() && state.types(&with_unknown).is_empty());
}

#[test]
fn list_follows_prefixes_and_depth() {
    let (state, _) = state();
    let all = state.list(&[], 0);
    assert_eq!(
        all.names,
        [
            "cables",
            "io.retries",
            "joint_states_writer",
            "live_parameters",
            "mode",
            "rate_hz",
            "use_sim_time"
        ]
    );
    assert_eq!(all.prefixes, ["io"]);
    assert_eq!(
        state.list(&[], 1).names,
        [
            "cables",
            "joint_states_writer",
            "live_parameters",
            "mode",
            "rate_hz",
            "use_sim_time"
        ]
    );
    // rclcpp counts the `.` after the prefix: depth 2 reaches `io.retries`, 1 and 0 do not.
    assert_eq!(state.list(&["io".into()], 2).names, ["io.retries"]);
    assert!(state.list(&["io".into()], 1).names.is_empty());
    assert!(state.list(&["io".into()], 0).names.is_empty());
    assert_eq!(state.list(&["mode".into()], 0).names, ["mode"]);
}

/// A node with one safety parameter.
#[derive(Clone, Debug, Default, PartialEq)]
struct Guarded {
    timeout_s: f64,
}

impl NodeConfig for Guarded {
    fn declare(&self) -> Vec<crate::params::ParamSpec> {
        vec![
            crate::params::ParamSpec::new("timeout_s", ParamValue::Double(0.5), "timeout, s")
                .double_range(0.01, 2.0)
                .safety(),
        ]
    }

    fn from_parameters(p: &Parameters) -> Result<Self, crate::params::ParamError> {
        Ok(Self {
            timeout_s: p.double("timeout_s")?,
        })
    }
}

fn guarded(live: &[&str]) -> (ParameterState<Guarded>, watch::Receiver<Guarded>) {
    let mut parameters = Parameters::defaults(Guarded::default().declare());
    let named = ParamValue::StringArray(live.iter().map(|n| n.to_string()).collect());
    parameters
        .set("-p", "/g", "live_parameters", named)
        .unwrap();
    let config = Guarded::from_parameters(&parameters).unwrap();
    let (tx, rx) = watch::channel(config);
    (
        ParameterState::new("/cdpm/guard", parameters, tx, RosClock::new(false)),
        rx,
    )
}

#[test]
fn a_safety_parameter_changes_live_only_when_named_at_start_and_within_its_hard_bounds() {
    let (fixed, config) = guarded(&[]);
    let refused = fixed.set(&[change("timeout_s", ParamValue::Double(1.0))]);
    assert_eq!(
        refused[0].reason,
        "parameter 'timeout_s' is a safety parameter, fixed while /cdpm/guard runs; to \
         change it live, name it in live_parameters at start"
    );
    assert!(fixed.describe(&["timeout_s".into()])[0].read_only);
    assert_eq!(config.borrow().timeout_s, 0.5);
    let (named, config) = guarded(&["timeout_s"]);
    assert!(!named.describe(&["timeout_s".into()])[0].read_only);
    let accepted = named.set(&[change("timeout_s", ParamValue::Double(1.0))]);
    assert!(accepted[0].successful, "{}", accepted[0].reason);
    assert_eq!(config.borrow().timeout_s, 1.0);
    let too_long = named.set(&[change("timeout_s", ParamValue::Double(3600.0))]);
    assert_eq!(
        too_long[0].reason,
        "parameter service: parameter 'timeout_s': 3600 is outside [0.01, 2]"
    );
    // live_parameters itself is fixed, and names only safety parameters.
    let widen = named.set(&[change(
        "live_parameters",
        ParamValue::StringArray(vec!["timeout_s".into()]),
    )]);
    assert!(!widen[0].successful);
    let mut parameters = Parameters::defaults(Demo::default().declare());
    let not_safety = ParamValue::StringArray(vec!["rate_hz".into()]);
    assert_eq!(
        parameters
            .set("-p", "/d", "live_parameters", not_safety)
            .unwrap_err()
            .to_string(),
        "-p: parameter 'live_parameters': 'rate_hz' is not a safety parameter of this node \
         (they are: none)"
    );
}
