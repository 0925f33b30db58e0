//! The robot's frame and joint names, in one place for the URDF, `joint_states` and `/tf`.

/// The platform's frame, root of its own description.
pub const PLATFORM: &str = "platform";

/// The frame (and fixed joint) of rail `index` (0-based): `rail_1`, `rail_2`, …
pub fn rail(index: usize) -> String {
    format!("rail_{}", index + 1)
}

/// The frame, and the prismatic joint in the URDF and `joint_states`, of cable `cable`'s
/// carriage: `<cable>_carriage`.
pub fn carriage(cable: &str) -> String {
    format!("{cable}_carriage")
}

/// The frame of cable `index`'s anchor on the platform (0-based): `anchor_1`, `anchor_2`, …
pub fn anchor(index: usize) -> String {
    format!("anchor_{}", index + 1)
}
