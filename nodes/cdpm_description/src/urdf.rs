//! The robot file as URDF, for `robot_state_publisher`, RViz and every ROS tool that reads
//! `robot_description`. No DDS.
//!
//! The frame, rails and carriages are one tree rooted at the robot's world frame: a fixed joint
//! per rail (`rail_<i>` at the rail's foot, axes as the world's) and a prismatic joint per
//! carriage, named as in `joint_states` (`<cable>_carriage`), along the rail's z from its foot,
//! so the joint's position is the carriage's height. The platform hangs on eight cables, a
//! closed chain URDF cannot express, and a second root or a floating joint would stop
//! `robot_state_publisher`: it is a second description rooted at `platform`, with a fixed
//! `anchor_<i>` frame per cable, placed in the world by `/tf`.

use std::io;

use cdpm_core::robot::Robot;
use cdpm_ros::frames;
use quick_xml::Writer;
use quick_xml::events::{BytesDecl, Event};

/// Width of a rail's drawn section, m (the markers draw rails as wide).
pub const RAIL_WIDTH_M: f64 = 0.04;
/// Size of a drawn carriage, m (the markers draw carriages as large).
pub const CARRIAGE_SIZE_M: [f64; 3] = [0.12, 0.12, 0.06];
/// Radius of a drawn anchor, m.
const ANCHOR_RADIUS_M: f64 = 0.02;

/// The frame, rails and carriages of `robot` as URDF.
pub fn robot_urdf(robot: &Robot) -> String {
    document(&robot.name, |w| {
        link(w, &robot.frame_id, None)?;
        for (index, rail) in robot.rails.iter().enumerate() {
            // Drawn over the span its carriages may travel.
            let span = robot.rail_span(index);
            let size = [RAIL_WIDTH_M, RAIL_WIDTH_M, span.max - span.min];
            let visual = Visual::Box(size, [0.0, 0.0, span.mid()], "rail");
            let name = frames::rail(index);
            link(w, &name, Some(visual))?;
            let origin = [rail.xy.x, rail.xy.y, 0.0];
            joint(w, &name, "fixed", &robot.frame_id, &name, origin, None)?;
        }
        for cable in &robot.cables {
            let name = frames::carriage(&cable.name);
            link(
                w,
                &name,
                Some(Visual::Box(CARRIAGE_SIZE_M, [0.0; 3], "carriage")),
            )?;
            let limit = Limit {
                lower: cable.z_limits.min,
                upper: cable.z_limits.max,
                velocity: robot.actuators.carriage_max_speed,
            };
            let rail = frames::rail(cable.rail);
            joint(w, &name, "prismatic", &rail, &name, [0.0; 3], Some(limit))?;
        }
        Ok(())
    })
}

/// The platform of `robot` as URDF: the box its anchors span, and a frame at each anchor.
pub fn platform_urdf(robot: &Robot) -> String {
    document(&format!("{}_platform", robot.name), |w| {
        let bounds = robot.platform_box();
        let size = bounds.max - bounds.min;
        let visual = Visual::Box(size.into(), bounds.center().into(), "platform");
        link(w, frames::PLATFORM, Some(visual))?;
        for (index, cable) in robot.cables.iter().enumerate() {
            let name = frames::anchor(index);
            link(w, &name, Some(Visual::Sphere(ANCHOR_RADIUS_M, "anchor")))?;
            joint(
                w,
                &name,
                "fixed",
                frames::PLATFORM,
                &name,
                cable.anchor.into(),
                None,
            )?;
        }
        Ok(())
    })
}

/// What a link looks like in RViz.
enum Visual<'a> {
    /// A box of this size at this offset, in this material.
    Box([f64; 3], [f64; 3], &'a str),
    /// A sphere of this radius, in this material.
    Sphere(f64, &'a str),
}

/// A prismatic joint's range and speed.
struct Limit {
    lower: f64,
    upper: f64,
    velocity: f64,
}

/// The colours the visuals use, by material name.
const MATERIALS: [(&str, &str); 4] = [
    ("rail", "0.6 0.6 0.6 1"),
    ("carriage", "0.1 0.4 0.8 1"),
    ("platform", "0.9 0.6 0.1 0.8"),
    ("anchor", "0.2 0.2 0.2 1"),
];

type Out = Writer<Vec<u8>>;

/// A `<robot>` named `name` holding what `body` writes, after the materials.
fn document(name: &str, body: impl FnOnce(&mut Out) -> io::Result<()>) -> String {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    let written = w
        .write_event(Event::Decl(BytesDecl::new("1.0", Some("utf-8"), None)))
        .and_then(|()| {
            w.create_element("robot")
                .with_attribute(("name", name))
                .write_inner_content(|w| {
                    for (material, rgba) in MATERIALS {
                        w.create_element("material")
                            .with_attribute(("name", material))
                            .write_inner_content(|w| {
                                w.create_element("color")
                                    .with_attribute(("rgba", rgba))
                                    .write_empty()
                                    .map(|_| ())
                            })?;
                    }
                    body(w)
                })
                .map(|_| ())
        });
    // Writing to memory cannot fail.
    written.expect("an in-memory URDF");
    String::from_utf8(w.into_inner()).expect("quick-xml writes UTF-8")
}

fn xyz(v: [f64; 3]) -> String {
    format!("{} {} {}", v[0], v[1], v[2])
}

fn link(w: &mut Out, name: &str, visual: Option<Visual>) -> io::Result<()> {
    let element = w.create_element("link").with_attribute(("name", name));
    let Some(visual) = visual else {
        return element.write_empty().map(|_| ());
    };
    element
        .write_inner_content(|w| {
            w.create_element("visual").write_inner_content(|w| {
                let (origin, material) = match &visual {
                    Visual::Box(_, origin, material) => (*origin, *material),
                    Visual::Sphere(_, material) => ([0.0; 3], *material),
                };
                w.create_element("origin")
                    .with_attributes([("xyz", xyz(origin).as_str()), ("rpy", "0 0 0")])
                    .write_empty()?;
                w.create_element("geometry").write_inner_content(|w| {
                    match &visual {
                        Visual::Box(size, _, _) => w
                            .create_element("box")
                            .with_attribute(("size", xyz(*size).as_str()))
                            .write_empty()?,
                        Visual::Sphere(radius, _) => w
                            .create_element("sphere")
                            .with_attribute(("radius", radius.to_string().as_str()))
                            .write_empty()?,
                    };
                    Ok(())
                })?;
                w.create_element("material")
                    .with_attribute(("name", material))
                    .write_empty()
                    .map(|_| ())
            })?;
            Ok(())
        })
        .map(|_| ())
}

fn joint(
    w: &mut Out,
    name: &str,
    kind: &str,
    parent: &str,
    child: &str,
    origin: [f64; 3],
    limit: Option<Limit>,
) -> io::Result<()> {
    w.create_element("joint")
        .with_attributes([("name", name), ("type", kind)])
        .write_inner_content(|w| {
            w.create_element("parent")
                .with_attribute(("link", parent))
                .write_empty()?;
            w.create_element("child")
                .with_attribute(("link", child))
                .write_empty()?;
            w.create_element("origin")
                .with_attributes([("xyz", xyz(origin).as_str()), ("rpy", "0 0 0")])
                .write_empty()?;
            if let Some(limit) = &limit {
                w.create_element("axis")
                    .with_attribute(("xyz", "0 0 1"))
                    .write_empty()?;
                // The robot file gives no drive force: effort 0, which URDF reads as unknown.
                let (lower, upper) = (limit.lower.to_string(), limit.upper.to_string());
                let velocity = limit.velocity.to_string();
                w.create_element("limit")
                    .with_attributes([
                        ("lower", lower.as_str()),
                        ("upper", upper.as_str()),
                        ("velocity", velocity.as_str()),
                        ("effort", "0"),
                    ])
                    .write_empty()?;
            }
            Ok(())
        })
        .map(|_| ())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn thesis() -> Robot {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../params/robots/thesis_8cable.yaml"
        );
        Robot::load(path).unwrap()
    }

    #[test]
    fn the_thesis_robot_has_a_prismatic_joint_per_carriage_on_its_rail() {
        let urdf = robot_urdf(&thesis());
        assert!(urdf.starts_with("<?xml version=\"1.0\" encoding=\"utf-8\"?>"));
        assert_eq!(urdf.matches("type=\"prismatic\"").count(), 8);
        assert_eq!(urdf.matches("type=\"fixed\"").count(), 4);
        // Cable 7's carriage rides rail 4, at (7, 0).
        let joint = urdf
            .split("<joint name=\"cable_7_carriage\"")
            .nth(1)
            .unwrap();
        let joint = &joint[..joint.find("</joint>").unwrap()];
        assert!(joint.contains("<parent link=\"rail_4\"/>"), "{joint}");
        assert!(
            joint.contains("<limit lower=\"0\" upper=\"10\" velocity=\"1\" effort=\"0\"/>"),
            "{joint}"
        );
        assert!(urdf.contains("<joint name=\"rail_4\" type=\"fixed\">"));
        assert!(urdf.contains("<origin xyz=\"7 0 0\" rpy=\"0 0 0\"/>"));
    }

    #[test]
    fn names_are_escaped_and_the_platform_is_its_own_tree() {
        let mut robot = thesis();
        robot.name = "a<b&\"c\"".into();
        let urdf = robot_urdf(&robot);
        assert!(
            urdf.contains("<robot name=\"a&lt;b&amp;&quot;c&quot;\">"),
            "{urdf}"
        );
        let platform = platform_urdf(&robot);
        assert_eq!(platform.matches("<link name=\"anchor_").count(), 8);
        assert!(platform.contains("<parent link=\"platform\"/>"));
        assert!(!platform.contains("world"));
        // Anchor 1 at (-0.15, -0.25, -0.25); the box spans ±0.25 in every axis.
        assert!(platform.contains("<origin xyz=\"-0.15 -0.25 -0.25\" rpy=\"0 0 0\"/>"));
        assert!(platform.contains("<box size=\"0.5 0.5 0.5\"/>"));
    }
}
