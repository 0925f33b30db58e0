//! ROS4HRI (REP-155), field for field as in the `hri_msgs` interface package (release 2.x,
//! unchanged since 0.1): the list of tracked bodies on `/humans/bodies/tracked`. Each body's
//! joints are TF frames (`body_<id>`, `l_wrist_<id>` …), read from `/tf`.

use serde::{Deserialize, Serialize};

use crate::ros_message;
use crate::std_msgs::Header;

/// `hri_msgs/msg/IdsList`: the ids of the bodies (faces, voices, persons) tracked now.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct IdsList {
    /// When they were seen; the frame is unused.
    pub header: Header,
    /// One per body.
    pub ids: Vec<String>,
}

ros_message!(IdsList, "hri_msgs", "IdsList");
