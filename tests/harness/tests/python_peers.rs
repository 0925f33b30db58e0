//! The Python peers and readers the tests run are the ones `scripts/setup-tests` installed into
//! the project's virtual environment, not whatever the system interpreter has. (A namespace
//! package has no `__file__`: its folder counts.)

use std::path::{Path, PathBuf};

use cdpm_test_harness::python;

/// Every module of `tests/interop/requirements.txt` that a test imports.
const PEER_MODULES: [&str; 4] = ["cyclonedds", "mcap", "mcap_ros2", "rosbags"];

fn canonical(path: &str) -> PathBuf {
    Path::new(path)
        .canonicalize()
        .unwrap_or_else(|e| panic!("{path}: {e}"))
}

#[test]
fn the_peers_are_imported_from_the_virtual_environment_the_tests_were_given() {
    let script = format!(
        "import importlib, sys\nprint(sys.prefix)\nprint(sys.base_prefix)\n\
         for name in {PEER_MODULES:?}:\n    module = importlib.import_module(name)\n    \
         print(module.__file__ or list(module.__path__)[0])\n"
    );
    let output = python::command()
        .args(["-c", &script])
        .output()
        .unwrap_or_else(|e| panic!("{} ({e})", python::hint()));
    assert!(
        output.status.success(),
        "{}:\n{}",
        python::hint(),
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8(output.stdout).unwrap();
    let lines: Vec<&str> = stdout.lines().collect();
    let [prefix, base_prefix, modules @ ..] = &lines[..] else {
        panic!("unexpected output: {stdout}");
    };
    assert_eq!(modules.len(), PEER_MODULES.len(), "{stdout}");
    let Ok(given) = std::env::var(python::VARIABLE) else {
        eprintln!(
            "${} is not set: the peers import, from wherever",
            python::VARIABLE
        );
        return;
    };
    assert_ne!(
        prefix, base_prefix,
        "{given} is not a virtual environment's interpreter (its prefix is the system's, {base_prefix})"
    );
    // The environment is the folder above the interpreter's bin/ (the interpreter itself is
    // a link to the system's).
    let environment = Path::new(&given)
        .parent()
        .and_then(Path::parent)
        .map(|dir| canonical(&dir.to_string_lossy()))
        .unwrap_or_else(|| panic!("{given} is not in a bin/ folder"));
    assert_eq!(
        canonical(prefix),
        environment,
        "{given} runs another environment"
    );
    for (name, file) in PEER_MODULES.iter().zip(modules) {
        assert!(
            canonical(file).starts_with(&environment),
            "{name} is imported from {file}, outside the virtual environment {}",
            environment.display()
        );
    }
}
