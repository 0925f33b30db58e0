//! The Python interpreter the tests run the independent peers and readers with
//! (`tests/interop/`): `$CDPM_PYTHON`, which `scripts/test` sets to the project's virtual
//! environment (`.venv`, where `scripts/setup-tests` installs `tests/interop/requirements.txt`),
//! else `python3` on `PATH`.

use std::process::Command;
use std::sync::Once;

/// The environment variable that names the interpreter.
pub const VARIABLE: &str = "CDPM_PYTHON";

/// The interpreter, and where the choice came from. Says which on stderr, once per process.
pub fn interpreter() -> (String, &'static str) {
    static SAID: Once = Once::new();
    let chosen = match std::env::var(VARIABLE) {
        Ok(path) if !path.is_empty() => (path, "from $CDPM_PYTHON"),
        _ => (
            "python3".to_owned(),
            "python3 on PATH: $CDPM_PYTHON is not set (scripts/test sets it)",
        ),
    };
    SAID.call_once(|| eprintln!("Python peers: {} ({})", chosen.0, chosen.1));
    chosen
}

/// A command running the interpreter.
pub fn command() -> Command {
    Command::new(interpreter().0)
}

/// What to do when a peer or reader does not start: the interpreter used and how to set it up.
pub fn hint() -> String {
    let (path, origin) = interpreter();
    format!(
        "the Python peers ({path}, {origin}) need tests/interop/requirements.txt: run the tests \
         with scripts/test, which installs them into .venv"
    )
}
