//! The machine against rcl_lifecycle's default one (`default_state_machine.c`, Jazzy).

use super::*;

fn by_id(id: u8) -> msgs::Transition {
    msgs::Transition {
        id,
        label: String::new(),
    }
}

fn by_label(label: &str) -> msgs::Transition {
    msgs::Transition {
        id: 0,
        label: label.to_owned(),
    }
}

/// Runs `asked` with a callback that `succeeds` or not: the two steps, their states.
fn run(machine: &mut Machine, asked: msgs::Transition, succeeds: bool) -> (State, State) {
    let (into, _) = machine.begin(&asked).unwrap();
    let out = machine.finish(succeeds).unwrap();
    assert_eq!(into.goal, out.start);
    (into.goal, out.goal)
}

#[test]
fn configure_activate_deactivate_cleanup_go_through_their_transition_states() {
    let mut machine = Machine::default();
    assert_eq!(machine.state(), Unconfigured);
    assert_eq!(run(&mut machine, by_id(1), true), (Configuring, Inactive));
    assert_eq!(run(&mut machine, by_id(3), true), (Activating, Active));
    assert_eq!(run(&mut machine, by_id(4), true), (Deactivating, Inactive));
    assert_eq!(
        run(&mut machine, by_id(2), true),
        (CleaningUp, Unconfigured)
    );
}

#[test]
fn a_failed_callback_goes_back_where_its_transition_started() {
    let mut machine = Machine::default();
    assert_eq!(
        run(&mut machine, by_label("configure"), false),
        (Configuring, Unconfigured)
    );
    run(&mut machine, by_label("configure"), true);
    assert_eq!(
        run(&mut machine, by_label("activate"), false),
        (Activating, Inactive)
    );
    run(&mut machine, by_label("activate"), true);
    assert_eq!(
        run(&mut machine, by_label("deactivate"), false),
        (Deactivating, Active)
    );
}

#[test]
fn the_label_wins_over_the_id_and_shutdown_is_one_label_for_three_ids() {
    // `ros2 service call … "{transition: {label: shutdown}}"` sends id 0.
    for (setup, id) in [(vec![], 5), (vec![1], 6), (vec![1, 3], 7)] {
        let mut machine = Machine::default();
        for step in setup {
            run(&mut machine, by_id(step), true);
        }
        let (edge, step) = machine
            .begin(&msgs::Transition {
                id: 3,
                label: "shutdown".into(),
            })
            .unwrap();
        assert_eq!((edge.id, step), (id, Step::Shutdown));
        // A shutdown ends finalized even when its callback fails, and nothing leaves it.
        assert_eq!(machine.finish(false).unwrap().goal, Finalized);
        assert_eq!(machine.available().count(), 0);
    }
}

#[test]
fn a_transition_not_valid_now_is_refused_with_the_valid_ones() {
    let mut machine = Machine::default();
    assert_eq!(
        machine.begin(&by_label("activate")).unwrap_err(),
        "no 'activate' from unconfigured (valid: configure [1], shutdown [5])"
    );
    assert_eq!(
        machine.begin(&by_id(4)).unwrap_err(),
        "no transition 4 from unconfigured (valid: configure [1], shutdown [5])"
    );
    // Private transitions are not asked for; nor is anything while a callback runs.
    assert!(machine.begin(&by_id(10)).is_err());
    machine.begin(&by_id(1)).unwrap();
    assert!(machine.begin(&by_label("transition_success")).is_err());
    assert!(machine.begin(&by_id(1)).is_err());
    assert_eq!(machine.state(), Configuring);
    // Outside a transition there is nothing to finish.
    machine.finish(true).unwrap();
    assert_eq!(machine.finish(true), None);
}

#[test]
fn the_graph_is_rcls_and_each_state_offers_what_rcl_offers() {
    let ids = |state: State| {
        let machine = Machine { state };
        machine.available().map(|e| e.id).collect::<Vec<_>>()
    };
    assert_eq!(ids(Unconfigured), [1, 5]);
    assert_eq!(ids(Inactive), [2, 3, 6]);
    assert_eq!(ids(Active), [4, 7]);
    assert_eq!(ids(Finalized), Vec::<u8>::new());
    assert_eq!(ids(Configuring), [10, 11, 12]);
    assert_eq!(ids(ErrorProcessing), [60, 61, 62]);
    // Every edge joins two states of the machine, and ids are unique.
    let mut seen: Vec<u8> = GRAPH.iter().map(|e| e.id).collect();
    seen.sort();
    seen.dedup();
    assert_eq!(seen.len(), GRAPH.len());
    for edge in GRAPH {
        assert!(STATES.contains(&edge.start) && STATES.contains(&edge.goal));
    }
    let labels: Vec<&str> = STATES.iter().map(|s| s.label()).collect();
    assert_eq!(
        labels[..5],
        ["unknown", "unconfigured", "inactive", "active", "finalized"]
    );
    assert_eq!(
        STATES.iter().map(|s| *s as u8).collect::<Vec<_>>(),
        [0, 1, 2, 3, 4, 10, 11, 12, 13, 14, 15]
    );
}

#[test]
fn managed_makes_on_configure_needs_it_to_activate_and_hands_back_what_was_active() {
    let mut managed = Managed::<u32>::default();
    let never = || -> Result<u32, String> { panic!("only configure makes") };
    assert_eq!(
        managed.step(Step::Activate, never).unwrap_err(),
        "not configured"
    );
    assert_eq!(managed.step(Step::Deactivate, never), Ok(None));
    assert_eq!(
        managed.step(Step::Configure, || Err("no robot file".into())),
        Err("no robot file".into())
    );
    assert_eq!(managed.configured(), None);
    assert_eq!(managed.step(Step::Configure, || Ok(7)), Ok(Some(&mut 7)));
    assert_eq!(managed.active(), None, "configured, not active");
    assert_eq!(managed.step(Step::Activate, never), Ok(Some(&mut 7)));
    *managed.active().unwrap() += 1;
    assert_eq!(
        managed.step(Step::Deactivate, never),
        Ok(Some(&mut 8)),
        "what was active, to stop"
    );
    assert_eq!(managed.active(), None);
    assert_eq!(
        managed.step(Step::Shutdown, never),
        Ok(None),
        "nothing active"
    );
    assert_eq!(managed.configured(), Some(&mut 8), "inactive keeps it");
    assert_eq!(managed.step(Step::Cleanup, never), Ok(None));
    assert_eq!(managed.configured(), None);
    assert_eq!(
        managed.step(Step::Activate, never).unwrap_err(),
        "not configured"
    );
}
