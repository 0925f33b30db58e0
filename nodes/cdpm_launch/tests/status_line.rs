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
    let status = seen
        .split(['\r', '\n'])
        .rfind(|l| l.contains(" · held "))
        .unwrap_or_else(|| panic!("no status line: {seen}"));
    assert!(status.contains("tick "), "{status}");
    assert!(status.contains(" · closest cable_"), "{status}");
    assert!(status.contains(" · worst margin "), "{status}");

    let piped = tempfile::tempdir().unwrap();
    let output = launcher_for(&file, piped.path(), "78").output().unwrap();
    assert!(output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !stderr.contains(" · held "),
        "a pipe gets no status line: {stderr}"
    );
}
