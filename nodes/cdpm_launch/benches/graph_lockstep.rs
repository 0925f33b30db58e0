//! How long the graph takes for the thesis' 20 s circular trajectory in lockstep
//! (`launch_scripts/thesis_circular.yaml`, 200 ticks), as six processes and composed: the
//! launcher's wall clock, discovery, recording and summary included. Each run is in a private
//! network namespace (`unshare -rn`, loopback only).
//!
//! `cargo build --release --workspace && cargo bench -p cdpm_launch --bench graph_lockstep`

use std::path::{Path, PathBuf};
use std::process::Command;

use criterion::{Criterion, criterion_group, criterion_main};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn run_thesis_circular(runs: &Path, compose: bool) {
    let launch = format!(
        "ip link set lo up; exec {} launch_scripts/thesis_circular.yaml --runs {}{}",
        env!("CARGO_BIN_EXE_cdpm_launch"),
        runs.display(),
        if compose { " --compose" } else { "" }
    );
    let output = Command::new("unshare")
        .args(["-rn", "sh", "-c", &launch])
        .current_dir(repo())
        .output()
        .expect("unshare (util-linux)");
    assert!(
        output.status.success(),
        "the run failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
}

fn lockstep(c: &mut Criterion) {
    cdpm_test_harness::binaries::assert_fresh_beside(
        env!("CARGO_BIN_EXE_cdpm_launch"),
        cdpm_launch::launch_file::EXECUTABLES,
        "cargo build --release --workspace",
    );
    let runs = tempfile::tempdir().unwrap();
    let mut group = c.benchmark_group("thesis_circular_lockstep_200_ticks");
    group.sample_size(10);
    group.bench_function("processes", |b| {
        b.iter(|| run_thesis_circular(runs.path(), false))
    });
    group.bench_function("compose", |b| {
        b.iter(|| run_thesis_circular(runs.path(), true))
    });
    group.finish();
}

criterion_group!(benches, lockstep);
criterion_main!(benches);
