//! Parameters of `cdpm_human_sim`.

use cdpm_core::choice::Choice;
use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, ParamValue, Parameters};

use crate::params;

/// Which tracker's messages the simulated operator comes as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackerFormat {
    /// `cdpm_msgs/HumanSkeletonArray` on `tracker/skeletons`.
    Native,
    /// An Azure Kinect's `visualization_msgs/MarkerArray` on `/body_tracking_data`.
    AzureKinect,
    /// A ZED camera's `zed_msgs/ObjectsStamped` (body format 38) on
    /// `/zed/zed_node/body_trk/skeletons`.
    Zed,
    /// A ROS4HRI tracker's `hri_msgs/IdsList` on `/humans/bodies/tracked`, the joints as TF
    /// frames on `/tf`.
    Ros4Hri,
}

impl Choice for TrackerFormat {
    const ALL: &'static [Self] = &[Self::Native, Self::AzureKinect, Self::Zed, Self::Ros4Hri];

    fn name(self) -> &'static str {
        match self {
            Self::Native => "native",
            Self::AzureKinect => "azure_kinect",
            Self::Zed => "zed",
            Self::Ros4Hri => "ros4hri",
        }
    }
}

/// Parameters of `cdpm_human_sim`.
#[derive(Clone, Debug, PartialEq)]
pub struct HumanSimConfig {
    /// The operator's script.
    pub operator_file: String,
    /// The format published.
    pub format: TrackerFormat,
    /// The operator's body number (Azure Kinect), tracking id (ZED) or body id (ROS4HRI).
    pub body_id: i64,
    /// Frame of the published joints.
    pub frame_id: String,
}

impl Default for HumanSimConfig {
    fn default() -> Self {
        Self {
            operator_file: String::new(),
            format: TrackerFormat::Native,
            body_id: 1,
            frame_id: "world".into(),
        }
    }
}

impl NodeConfig for HumanSimConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        vec![
            ParamSpec::new(
                "operator_file",
                ParamValue::String(self.operator_file.clone()),
                "the scripted operator (YAML: params/operators/)",
            ),
            params::choice_spec("format", self.format, "tracker format published"),
            ParamSpec::new(
                "body_id",
                ParamValue::Integer(self.body_id),
                "the operator's number: azure_kinect body (marker ids body·100 + joint), zed tracking \
                 id, ros4hri body id (frames <link>_<id>)",
            )
            .integer_range(0, 1000),
            params::frame_id_spec(&self.frame_id),
        ]
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            operator_file: params::required_string(p, "operator_file")?,
            format: params::choice_param(p, "format")?,
            body_id: p.integer("body_id")?,
            frame_id: p.string("frame_id")?,
        })
    }
}
