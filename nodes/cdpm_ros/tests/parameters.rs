//! The parameter services over DDS: another node describes, reads and sets a node's parameters
//! with the rcl_interfaces services, as `ros2 param` does.

mod support;

use std::time::Duration;

use cdpm_ros::args::RosArgs;
use cdpm_ros::params::ParamValue;
use cdpm_test_harness::isolation::rerun_isolated;
use cdpm_test_harness::parameters::{call, client};
use ros2_client::ParameterValue as WireValue;
use ros2_client::dds::Client;
use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces::{
    DescribeParametersRequest, DescribeParametersResponse, GetParametersRequest,
    GetParametersResponse, SetParametersRequest, SetParametersResponse,
};
use support::{Tick, localhost, start_node_with};

#[test]
fn parameters_are_described_read_and_set_live_over_dds() {
    if rerun_isolated("parameters_are_described_read_and_set_live_over_dds", "") {
        return;
    }
    support::runtime().block_on(async {
        let environment = localhost(31);
        let args = RosArgs::default().with_param("rate_hz", ParamValue::Double(50.0));
        let ticker = start_node_with::<Tick>(environment, "ticker", "/cdpm", args);
        let mut updates = ticker.config_updates();
        let mut tool = support::start_tool_node(environment, "param_tool", "/cdpm");
        let node = tool.inner();
        let describe: Client<DescribeParametersRequest, DescribeParametersResponse> = client(
            node,
            "/cdpm/ticker/describe_parameters",
            "DescribeParameters",
        );
        let get: Client<GetParametersRequest, GetParametersResponse> =
            client(node, "/cdpm/ticker/get_parameters", "GetParameters");
        let set: Client<SetParametersRequest, SetParametersResponse> =
            client(node, "/cdpm/ticker/set_parameters", "SetParameters");

        let names = vec!["rate_hz".to_owned(), "mode".to_owned()];
        let described = call(
            &describe,
            node,
            DescribeParametersRequest {
                names: names.clone(),
            },
        )
        .await;
        let rate = &described.values[0];
        assert_eq!(
            (rate.description.as_str(), rate.read_only),
            ("tick rate, Hz", false)
        );
        assert_eq!(rate.floating_point_range[0].to_value, 2000.0);
        assert!(described.values[1].read_only);
        assert_eq!(
            described.values[1].additional_constraints,
            "one of: lockstep, realtime"
        );

        let values = call(&get, node, GetParametersRequest { names })
            .await
            .values;
        assert_eq!(values[0].double_value, 50.0, "the -p value");
        assert_eq!(values[1].string_value, "lockstep");

        let to_wire = |name: &str, value: ParamValue| raw::Parameter {
            name: name.to_owned(),
            value: WireValue::from(value).into(),
        };
        let parameter = vec![
            to_wire("rate_hz", ParamValue::Double(200.0)),
            to_wire("mode", ParamValue::String("realtime".into())),
            to_wire("rate_hz", ParamValue::Double(-1.0)),
        ];
        let results = call(&set, node, SetParametersRequest { parameter })
            .await
            .results;
        assert!(results[0].successful, "{}", results[0].reason);
        assert!(
            !results[1].successful && results[1].reason.contains("fixed while /cdpm/ticker runs")
        );
        assert!(!results[2].successful && results[2].reason.contains("-1 is outside [0.1, 2000]"));

        tokio::time::timeout(
            Duration::from_secs(5),
            updates.wait_for(|c| c.rate_hz == 200.0),
        )
        .await
        .expect("the node saw the new rate")
        .unwrap();
        assert_eq!(
            ticker.config(),
            Tick {
                rate_hz: 200.0,
                mode: "lockstep".into()
            }
        );
    });
}
