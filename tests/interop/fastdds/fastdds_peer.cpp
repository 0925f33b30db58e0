// An independent DDS peer built with eProsima Fast DDS, ROS 2's default middleware: it joins
// the cdpm graph as a ROS 2 node on Fast DDS would (topics `rt/<name>`, types
// `<package>::msg::dds_::<Type>_` from ros2_types.idl, XCDR1), publishes a target pose on
// `target_pose` every 100 ms, and reads `joint_states` and our `cdpm_msgs/CableTensions` on
// `tensions`, printing each sample, and each writer discovery finds, as a JSON line. Discovery
// is unicast to 127.0.0.1 only.
//
//   fastdds_peer --domain 80 --namespace /cdpm --target 3.05,3.5,4.0,0,0,0,1 \
//       --joint-states 40 --tensions 20 --timeout 60
//
// Built by build.sh (fastddsgen for the types, g++ against the Debian Fast DDS packages).

#include <chrono>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include "ros2_typesPubSubTypes.h"

using namespace eprosima::fastdds::dds;
using eprosima::fastdds::rtps::UDPv4TransportDescriptor;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;

namespace {

struct Options {
    int domain = 0;
    std::string ns = "/cdpm";
    std::vector<double> target;
    int joint_states = 10;
    int tensions = 10;
    double timeout_s = 60.0;
};

[[noreturn]] void usage(const std::string& problem) {
    std::cerr << "fastdds_peer: " << problem << "\n";
    std::exit(2);
}

Options parse(int argc, char** argv) {
    Options options;
    for (int i = 1; i < argc; ++i) {
        std::string flag = argv[i];
        if (i + 1 >= argc) usage(flag + " needs a value");
        std::string value = argv[++i];
        if (flag == "--domain") options.domain = std::stoi(value);
        else if (flag == "--namespace") options.ns = value;
        else if (flag == "--joint-states") options.joint_states = std::stoi(value);
        else if (flag == "--tensions") options.tensions = std::stoi(value);
        else if (flag == "--timeout") options.timeout_s = std::stod(value);
        else if (flag == "--target") {
            std::stringstream list(value);
            for (std::string item; std::getline(list, item, ',');) options.target.push_back(std::stod(item));
            if (options.target.size() != 7) usage("--target takes x,y,z,qx,qy,qz,qw");
        } else usage("unknown option " + flag);
    }
    if (options.target.empty()) usage("--target is required");
    return options;
}

std::string numbers(const std::vector<double>& values) {
    std::ostringstream out;
    out << std::setprecision(17) << "[";
    for (size_t i = 0; i < values.size(); ++i) out << (i ? ", " : "") << values[i];
    out << "]";
    return out.str();
}

std::string quoted(const std::vector<std::string>& names) {
    std::ostringstream out;
    out << "[";
    for (size_t i = 0; i < names.size(); ++i) out << (i ? ", " : "") << "\"" << names[i] << "\"";
    out << "]";
    return out.str();
}

long long nanos(const builtin_interfaces::msg::dds_::Time_& t) {
    return static_cast<long long>(t.sec()) * 1000000000LL + t.nanosec();
}

// Loopback only: UDP on 127.0.0.1, discovery sent to the SPDP ports of participants 0..19 there.
DomainParticipantQos loopback_participant(int domain) {
    DomainParticipantQos qos;
    qos.name("cdpm_fastdds_peer");
    qos.transport().use_builtin_transports = false;
    auto udp = std::make_shared<UDPv4TransportDescriptor>();
    udp->interfaceWhiteList.push_back("127.0.0.1");
    qos.transport().user_transports.push_back(udp);
    for (int participant = 0; participant < 20; ++participant) {
        Locator_t peer;
        IPLocator::setIPv4(peer, 127, 0, 0, 1);
        peer.port = 7400 + 250 * domain + 10 + 2 * participant;
        qos.wire_protocol().builtin.initialPeersList.push_back(peer);
    }
    return qos;
}

// One line at a time on stdout: discovery callbacks come on Fast DDS's threads.
std::mutex output;

void print_line(const std::string& line) {
    std::lock_guard<std::mutex> lock(output);
    std::cout << line << std::endl;
}

// What discovery found: each writer discovered as a JSON line on stdout (the test checks that
// every node of the graph is seen whole), and on stderr, with the time since the start, which
// participants, which writers and which of our readers matched (shown when the peer fails).
class DiscoveryLog : public DomainParticipantListener {
public:
    void on_participant_discovery(DomainParticipant*,
                                  eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
        say("participant " + std::string(info.info.m_participantName.c_str()) + " status " +
            std::to_string(static_cast<int>(info.status)));
    }
    void on_publisher_discovery(DomainParticipant*,
                                eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
        std::string topic = info.info.topicName().c_str();
        say("writer on " + topic + " status " + std::to_string(static_cast<int>(info.status)));
        if (info.status == eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERED_WRITER) {
            print_line("{\"discovered_writer\": \"" + topic + "\"}");
        }
    }
    void on_subscription_matched(DataReader* reader, const SubscriptionMatchedStatus& status) override {
        say("reader " + reader->get_topicdescription()->get_name() + " matched " +
            std::to_string(status.current_count));
    }

private:
    void say(const std::string& what) {
        double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
        std::cerr << "fastdds_peer: " << std::fixed << std::setprecision(3) << t << " s: " << what
                  << std::endl;
    }
    std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace

int main(int argc, char** argv) {
    Options options = parse(argc, argv);
    auto* factory = DomainParticipantFactory::get_instance();
    DiscoveryLog discovery_log;
    DomainParticipant* participant = factory->create_participant(
        options.domain, loopback_participant(options.domain), &discovery_log);
    if (participant == nullptr) usage("cannot create the participant");

    TypeSupport joint_state_type(new sensor_msgs::msg::dds_::JointState_PubSubType());
    TypeSupport tensions_type(new cdpm_msgs::msg::dds_::CableTensions_PubSubType());
    TypeSupport pose_type(new geometry_msgs::msg::dds_::PoseStamped_PubSubType());
    joint_state_type.register_type(participant);
    tensions_type.register_type(participant);
    pose_type.register_type(participant);
    auto topic = [&](const std::string& name, const TypeSupport& type) {
        return participant->create_topic("rt" + options.ns + "/" + name, type.get_type_name(),
                                         TOPIC_QOS_DEFAULT);
    };
    Subscriber* subscriber = participant->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
    Publisher* publisher = participant->create_publisher(PUBLISHER_QOS_DEFAULT);
    DataReaderQos reader_qos = DATAREADER_QOS_DEFAULT;
    reader_qos.reliability().kind = RELIABLE_RELIABILITY_QOS;
    reader_qos.durability().kind = VOLATILE_DURABILITY_QOS;
    reader_qos.history().kind = KEEP_LAST_HISTORY_QOS;
    reader_qos.history().depth = 100;
    DataWriterQos writer_qos = DATAWRITER_QOS_DEFAULT;
    writer_qos.reliability().kind = RELIABLE_RELIABILITY_QOS;
    writer_qos.durability().kind = VOLATILE_DURABILITY_QOS;
    DataReader* joint_states =
        subscriber->create_datareader(topic("joint_states", joint_state_type), reader_qos);
    DataReader* tensions =
        subscriber->create_datareader(topic("tensions", tensions_type), reader_qos);
    DataWriter* targets = publisher->create_datawriter(topic("target_pose", pose_type), writer_qos);
    if (joint_states == nullptr || tensions == nullptr || targets == nullptr)
        usage("cannot create the readers and writer");
    print_line("{\"ready\": true}");

    geometry_msgs::msg::dds_::PoseStamped_ target;
    target.header().frame_id("world");
    target.pose().position().x(options.target[0]);
    target.pose().position().y(options.target[1]);
    target.pose().position().z(options.target[2]);
    target.pose().orientation().x(options.target[3]);
    target.pose().orientation().y(options.target[4]);
    target.pose().orientation().z(options.target[5]);
    target.pose().orientation().w(options.target[6]);

    int read_joint_states = 0, read_tensions = 0;
    auto start = std::chrono::steady_clock::now();
    auto last_sent = start - std::chrono::seconds(1);
    while (read_joint_states < options.joint_states || read_tensions < options.tensions) {
        auto now = std::chrono::steady_clock::now();
        if (std::chrono::duration<double>(now - start).count() > options.timeout_s) {
            std::cerr << "fastdds_peer: read " << read_joint_states << " joint_states and "
                      << read_tensions << " tensions within " << options.timeout_s << " s\n";
            return 1;
        }
        if (now - last_sent >= std::chrono::milliseconds(100)) {
            targets->write(&target);
            last_sent = now;
        }
        SampleInfo info;
        sensor_msgs::msg::dds_::JointState_ state;
        while (joint_states->take_next_sample(&state, &info) == ReturnCode_t::RETCODE_OK) {
            if (!info.valid_data) continue;
            ++read_joint_states;
            std::ostringstream line;
            line << "{\"topic\": \"joint_states\", \"stamp_ns\": " << nanos(state.header().stamp())
                 << ", \"name\": " << quoted(state.name()) << ", \"position\": "
                 << numbers(state.position()) << ", \"velocity\": " << numbers(state.velocity())
                 << ", \"effort\": " << numbers(state.effort()) << "}";
            print_line(line.str());
        }
        cdpm_msgs::msg::dds_::CableTensions_ allocation;
        while (tensions->take_next_sample(&allocation, &info) == ReturnCode_t::RETCODE_OK) {
            if (!info.valid_data) continue;
            ++read_tensions;
            std::ostringstream line;
            line << "{\"topic\": \"tensions\", \"stamp_ns\": " << nanos(allocation.header().stamp())
                 << ", \"name\": " << quoted(allocation.name()) << ", \"tension\": "
                 << numbers(allocation.tension()) << ", \"feasible\": "
                 << (allocation.feasible() ? "true" : "false") << ", \"method\": \""
                 << allocation.method() << "\"}";
            print_line(line.str());
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    participant->delete_contained_entities();
    factory->delete_participant(participant);
    return 0;
}
