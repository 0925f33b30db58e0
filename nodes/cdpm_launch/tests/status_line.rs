//! The launcher's live status line: drawn when stderr is a terminal (a pseudo-terminal made by
//! util-linux `script`), with the tick, the run's time, the holds, the closest pair and the
//! worst tension margin; absent when stderr is a pipe.

mod support;

use std::process::Command;

use cdpm_test_harness::isolation::rerun_isolated;
use support::{launcher_for, repo};

/// `command` as one line for a shell, each word quoted.
fn shell_line(command: &Command) -> String {
    let quote =
        |word: &std::ffi::OsStr| format!("'{}'", word.to_string_lossy().replace('\'', r"'\''"));
    let envs = command
        .get_envs()
        .filter_map(|(key, value)| Some(format!("{}={}", key.to_string_lossy(), quote(value?))));
    let words = std::iter::once(quote(command.get_program())).chain(command.get_args().map(quote));
    envs.chain(words).collect::<Vec<_>>().join(" ")
}

#[test]
fn a_terminal_shows_the_live_status_line_and_a_pipe_does_not() {
    if rerun_isolated(
        "a_terminal_shows_the_live_status_line_and_a_pipe_does_not",
        "",
    ) {
        return;
    }
    let file = repo().join("launch_scripts/thesis_circular.yaml");
    let on_terminal = tempfile::tempdir().unwrap();
    let line = shell_line(&launcher_for(&file, on_terminal.path(), "78"));
    let output = Command::new("script")
        .args(["-qfec", &line, "/dev/null"])
        .current_dir(repo())
        .output()
        .expect("util-linux script");
    let seen = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{seen}");
    assert!(seen.contains("200 ticks; "), "the summary line: {seen}");
    // Each drawing of the line once the first tick is measured, as the terminal got it: its
    // tick, time, closest distance and worst margin so far.
    let drawn: Vec<[f64; 4]> = seen
        .split(['\r', '\n'])
        .filter_map(|l| l.find("tick ").map(|at| &l[at..]))
        .filter(|l| l.contains(" · closest ") && l.contains(" · worst margin "))
        .map(|status| {
            let number = |after: &str, unit: &str| -> f64 {
                let rest = &status
                    [status.find(after).unwrap_or_else(|| panic!("{status}")) + after.len()..];
                let value = rest[..rest.find(unit).unwrap()].trim();
                let value = value.rsplit(' ').next().unwrap();
                value
                    .parse()
                    .unwrap_or_else(|_| panic!("{after}: {status}"))
            };
            [
                number("tick ", " ·"),
                number(" · ", " s · held"),
                number(" · closest cable_", " m"),
                number(" · worst margin ", " N"),
            ]
        })
        .collect();
    assert!(
        drawn.len() >= 2,
        "the line is redrawn as the run goes: {seen}"
    );
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(on_terminal.path().join("thesis_circular/summary.json")).unwrap(),
    )
    .unwrap();
    let closest = summary["clearance"]["cable_cable_min_m"].as_f64().unwrap();
    let margin = summary["tension"]["min_margin_n"].as_f64().unwrap();
    for pair in drawn.windows(2) {
        assert!(pair[1][0] >= pair[0][0], "ticks go on: {pair:?}");
    }
    for [tick, time_s, distance, worst] in drawn {
        assert!((1.0..=200.0).contains(&tick), "tick {tick}");
        // Lockstep at 10 Hz: the run's time is the tick's.
        assert!(
            (time_s - (tick - 1.0) * 0.1).abs() < 0.051,
            "tick {tick} at {time_s} s"
        );
        // Rounded as shown: never closer, nor a worse margin, than the run's own.
        assert!(
            distance >= closest - 0.0005,
            "{distance} m, the run's {closest} m"
        );
        assert!(worst >= margin - 0.05, "{worst} N, the run's {margin} N");
    }

    let piped = tempfile::tempdir().unwrap();
    let output = launcher_for(&file, piped.path(), "78").output().unwrap();
    assert!(output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !stderr.contains(" · held "),
        "a pipe gets no status line: {stderr}"
    );
}
