//! Parameters of `cdpm_reconfiguration`.

use cdpm_core::predictive::PredictiveConfig;
use cdpm_core::reconfig::{OnLimit, ThesisRuleConfig};
use cdpm_core::simulate::{Policy, PolicyKind};
use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, ParamValue, Parameters};

use crate::params;

/// Parameters of `cdpm_reconfiguration`.
#[derive(Clone, Debug, PartialEq)]
pub struct ReconfigurationConfig {
    /// Robot file.
    pub robot_file: String,
    /// The rule.
    pub policy: PolicyKind,
    /// The thesis rule's settings.
    pub rule: ThesisRuleConfig,
    /// The predictive rule's settings (its threshold is `rule`'s); its `rails`, the plant's
    /// `rail_model`, are also where both rules expect the carriages.
    pub predictive: PredictiveConfig,
    /// The trajectory file the predictive rule looks ahead along; empty: the commanded
    /// velocity.
    pub trajectory_file: String,
    /// Time between the poses the predictive rule checks ahead, s.
    pub lookahead_step_s: f64,
    /// Largest distance of a carriage from where its drive should have taken it before the
    /// trajectory is asked to pause, m.
    pub hold_tolerance_m: f64,
    /// A cable closer than this to a person's limb moves away, the platform holding, m.
    pub human_threshold_m: f64,
    /// World frame.
    pub frame_id: String,
}

impl ReconfigurationConfig {
    /// The rule these parameters choose.
    pub fn rule(&self) -> Policy {
        match self.policy {
            PolicyKind::Predictive => Policy::Predictive(PredictiveConfig {
                threshold_m: self.rule.threshold_m,
                ..self.predictive
            }),
            PolicyKind::Thesis => Policy::Thesis(self.rule),
        }
    }
}

impl Default for ReconfigurationConfig {
    fn default() -> Self {
        Self {
            robot_file: String::new(),
            policy: PolicyKind::Thesis,
            rule: ThesisRuleConfig::new(0.132),
            predictive: PredictiveConfig::new(0.132),
            trajectory_file: String::new(),
            lookahead_step_s: 0.1,
            hold_tolerance_m: 0.01,
            human_threshold_m: 0.35,
            frame_id: "world".into(),
        }
    }
}

impl NodeConfig for ReconfigurationConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        vec![
            params::robot_file_spec(&self.robot_file),
            params::choice_spec("policy", self.policy, "reconfiguration rule"),
            ParamSpec::new(
                "threshold_m",
                ParamValue::Double(self.rule.threshold_m),
                "pair distance that triggers a move, m",
            )
            .double_range(1e-6, 10.0),
            ParamSpec::new(
                "dq_m",
                ParamValue::Double(self.rule.step_m),
                "thesis rule: carriage step of one move (Δq), m",
            )
            .double_range(1e-6, 10.0),
            ParamSpec::new(
                "decision_period_s",
                ParamValue::Double(self.rule.decision_period_s),
                "thesis rule: time between decisions, s",
            )
            .double_range(1e-6, 3600.0),
            ParamSpec::new(
                "margin_m",
                ParamValue::Double(self.predictive.margin_m),
                "predictive rule: clearance aimed for above the threshold, m",
            )
            .double_range(1e-9, 1.0),
            ParamSpec::new(
                "horizon_s",
                ParamValue::Double(self.predictive.horizon_s),
                "predictive rule: how far ahead the motion is checked, s",
            )
            .double_range(1e-3, 60.0),
            ParamSpec::new(
                "return_home",
                ParamValue::Bool(self.predictive.return_home),
                "predictive rule: return the carriages home once clear by two margins",
            ),
            ParamSpec::new(
                "trajectory_file",
                ParamValue::String(self.trajectory_file.clone()),
                "predictive rule: trajectory CSV to look ahead along (empty: commanded velocity)",
            ),
            ParamSpec::new(
                "lookahead_step_s",
                ParamValue::Double(self.lookahead_step_s),
                "predictive rule: time between the poses checked ahead, s",
            )
            .double_range(1e-3, 10.0),
            params::rail_model_spec(
                self.predictive.rails,
                "how the plant's carriages follow their set-points (the plant's rail_model)",
            ),
            ParamSpec::new(
                "hold_tolerance_m",
                ParamValue::Double(self.hold_tolerance_m),
                "distance of a carriage from where its drive should have taken it that pauses \
                 the trajectory, m",
            )
            .double_range(0.0, 10.0),
            params::human_threshold_spec(self.human_threshold_m),
            params::frame_id_spec(&self.frame_id),
        ]
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        let rule = ThesisRuleConfig {
            threshold_m: p.double("threshold_m")?,
            step_m: p.double("dq_m")?,
            decision_period_s: p.double("decision_period_s")?,
            on_limit: OnLimit::Hold,
        };
        let predictive = PredictiveConfig {
            threshold_m: rule.threshold_m,
            margin_m: p.double("margin_m")?,
            horizon_s: p.double("horizon_s")?,
            return_home: p.bool("return_home")?,
            rails: params::choice_param(p, "rail_model")?,
        };
        Ok(Self {
            robot_file: params::robot_file_param(p)?,
            policy: params::choice_param(p, "policy")?,
            rule,
            predictive,
            trajectory_file: p.string("trajectory_file")?,
            lookahead_step_s: p.double("lookahead_step_s")?,
            hold_tolerance_m: p.double("hold_tolerance_m")?,
            human_threshold_m: p.double("human_threshold_m")?,
            frame_id: p.string("frame_id")?,
        })
    }
}
