//! Stereolabs ZED body tracking, field for field as in the `zed_msgs` interface package of
//! release 5.1.1 (zed-ros2-interfaces; unchanged through 5.3.0): `ObjectsStamped` on the ZED
//! wrapper's `~/body_trk/skeletons`. The 4.x releases named the package `zed_interfaces` with
//! the same layout: [`ZedInterfacesObjectsStamped`] is that name. Older releases are not read:
//! 3.6–3.8 (`zed_interfaces`, 34 keypoints), and the 18-keypoint layout of the package's first
//! commit (f766201, 2021-12-01, before any tagged release).

use serde::{Deserialize, Serialize};
use serde_big_array::BigArray;

use crate::ros_message;
use crate::std_msgs::Header;

/// How many keypoints a skeleton message holds, whatever the body format fills.
pub const KEYPOINTS: usize = 70;

/// `zed_msgs/msg/Keypoint3D`: a point, metres, in the header's frame; NaN when not seen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Keypoint3D {
    /// x, y, z.
    pub kp: [f32; 3],
}

/// `zed_msgs/msg/Keypoint2Df`: an image point, pixels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Keypoint2Df {
    /// u, v.
    pub kp: [f32; 2],
}

/// `zed_msgs/msg/Keypoint2Di`: an image point, whole pixels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Keypoint2Di {
    /// u, v.
    pub kp: [u32; 2],
}

/// `zed_msgs/msg/BoundingBox2Di`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BoundingBox2Di {
    /// The four corners.
    pub corners: [Keypoint2Di; 4],
}

/// `zed_msgs/msg/BoundingBox2Df`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BoundingBox2Df {
    /// The four corners.
    pub corners: [Keypoint2Df; 4],
}

/// `zed_msgs/msg/BoundingBox3D`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BoundingBox3D {
    /// The eight corners.
    pub corners: [Keypoint3D; 8],
}

/// `zed_msgs/msg/Skeleton2D`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Skeleton2D {
    /// The keypoints of the object's body format, then unused ones.
    #[serde(with = "BigArray")]
    pub keypoints: [Keypoint2Df; KEYPOINTS],
}

/// `zed_msgs/msg/Skeleton3D`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Skeleton3D {
    /// The keypoints of the object's body format, then unused ones.
    #[serde(with = "BigArray")]
    pub keypoints: [Keypoint3D; KEYPOINTS],
}

impl Default for Skeleton2D {
    fn default() -> Self {
        Self {
            keypoints: [Keypoint2Df::default(); KEYPOINTS],
        }
    }
}

impl Default for Skeleton3D {
    fn default() -> Self {
        Self {
            keypoints: [Keypoint3D::default(); KEYPOINTS],
        }
    }
}

/// `zed_msgs/msg/Object`: one detected object; under body tracking, a person.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Object {
    /// Class label.
    pub label: String,
    /// The tracking id.
    pub label_id: i16,
    /// Sub-class label.
    pub sublabel: String,
    /// Detection confidence, 1–99.
    pub confidence: f32,
    /// Centroid, metres.
    pub position: [f32; 3],
    /// Position covariance (upper triangle).
    pub position_covariance: [f32; 6],
    /// Velocity, m/s.
    pub velocity: [f32; 3],
    /// Whether tracking is on.
    pub tracking_available: bool,
    /// `Object::OFF`, `OK`, `SEARCHING` or `TERMINATE`.
    pub tracking_state: i8,
    /// 0 idle, 2 moving.
    pub action_state: i8,
    /// Image bounding box.
    pub bounding_box_2d: BoundingBox2Di,
    /// 3-D bounding box.
    pub bounding_box_3d: BoundingBox3D,
    /// Width, height, length, metres.
    pub dimensions_3d: [f32; 3],
    /// Whether `skeleton_3d` holds keypoints.
    pub skeleton_available: bool,
    /// `Object::BODY_18`, `BODY_34`, `BODY_38` or `BODY_70`.
    pub body_format: i8,
    /// Image bounding box of the head.
    pub head_bounding_box_2d: BoundingBox2Df,
    /// 3-D bounding box of the head.
    pub head_bounding_box_3d: BoundingBox3D,
    /// Centroid of the head, metres.
    pub head_position: [f32; 3],
    /// Keypoints in the image.
    pub skeleton_2d: Skeleton2D,
    /// Keypoints in space, metres.
    pub skeleton_3d: Skeleton3D,
}

impl Object {
    /// Not tracked: the object is not valid.
    pub const OFF: i8 = 0;
    /// Tracked.
    pub const OK: i8 = 1;
    /// Lost for a moment (occlusion): its trajectory is estimated.
    pub const SEARCHING: i8 = 2;
    /// The last searching state: the track is deleted at the next frame.
    pub const TERMINATE: i8 = 3;
    /// 18 keypoints (COCO order).
    pub const BODY_18: i8 = 0;
    /// 34 keypoints.
    pub const BODY_34: i8 = 1;
    /// 38 keypoints.
    pub const BODY_38: i8 = 2;
    /// 70 keypoints (the 38 body ones' first 30, then the hands).
    pub const BODY_70: i8 = 3;
}

/// `zed_msgs/msg/ObjectsStamped`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ObjectsStamped {
    /// Stamp and frame of every position.
    pub header: Header,
    /// The objects.
    pub objects: Vec<Object>,
}

/// `zed_interfaces/msg/ObjectsStamped` (ZED wrapper 4.x): the same message under the package's
/// old name.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct ZedInterfacesObjectsStamped(pub ObjectsStamped);

ros_message!(Keypoint3D, "zed_msgs", "Keypoint3D");
ros_message!(Keypoint2Df, "zed_msgs", "Keypoint2Df");
ros_message!(Keypoint2Di, "zed_msgs", "Keypoint2Di");
ros_message!(BoundingBox2Di, "zed_msgs", "BoundingBox2Di");
ros_message!(BoundingBox2Df, "zed_msgs", "BoundingBox2Df");
ros_message!(BoundingBox3D, "zed_msgs", "BoundingBox3D");
ros_message!(Skeleton2D, "zed_msgs", "Skeleton2D");
ros_message!(Skeleton3D, "zed_msgs", "Skeleton3D");
ros_message!(Object, "zed_msgs", "Object");
ros_message!(ObjectsStamped, "zed_msgs", "ObjectsStamped");
ros_message!(
    ZedInterfacesObjectsStamped,
    "zed_interfaces",
    "ObjectsStamped"
);
