//! `cdpm_launch`: starts the cdpm graph from a launch file, as processes or composed in one
//! process, records the run and writes its summary (the schema of `cdpm simulate --summary`)
//! computed from the recorded messages alone.

pub mod bag;
pub mod bring_up;
pub mod launch_file;
pub mod live;
pub mod mcap_file;
pub mod recorder;
pub mod run;
pub mod summary;
