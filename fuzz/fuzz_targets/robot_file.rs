//! Robot-file text: an error naming the field, or a robot whose home pose can be set up, never a
//! panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(robot) = cdpm_core::Robot::from_yaml(text)
    {
        let pose = cdpm_core::Pose::from_position(robot.workspace_box.center());
        let _ = cdpm_core::CableGeometry::compute(&robot, &pose, &robot.home_heights());
    }
});
