//! Params-file text (`--params-file`), as any node reads it: an error or parameters, never a
//! panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = cdpm_ros::params::read_params_text(text, "fuzz.yaml", "/cdpm/cdpm_plant");
        let _ = cdpm_ros::params::ParamValue::from_yaml_text(text);
    }
});
