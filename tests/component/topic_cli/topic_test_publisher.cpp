// Test publisher for the `nsteer topic` tests: a plain Fast DDS participant writing one nsteer
// message type at a fixed rate, with field values that are a known function of the sample index
// i (see fill()), so a test can check what `nsteer topic echo --json` decoded.
//
//   topic_test_publisher --domain D --topic NAME --type heartbeat|robot_state|controller_status
//                        [--rate HZ] [--reliable] [--transient-local] [--read TOPIC]
// Runs until SIGTERM / SIGINT. --read also creates a reader (of Heartbeat) on TOPIC, so reader
// counts can be checked.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>

#include <unistd.h>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <nsteer/msgs/types.hpp>

namespace fdds = eprosima::fastdds::dds;
using namespace nsteer;

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

void fill(system::Heartbeat& m, std::uint32_t i) {
  m.seq(i);
  m.node("pub_" + std::to_string(i));
  m.component_name("topic_test_publisher");
  m.backend("sim");
  m.host("local");
  m.pid(static_cast<std::int32_t>(getpid()));
  m.state(system::NODE_DEGRADED);
  m.detail("i=" + std::to_string(i));
}

void fill(actuation::RobotState& m, std::uint32_t i) {
  m.seq(i);
  m.mode(actuation::ROBOT_RUNNING);
  m.X_0_tcp().p().x(0.25 + i);
  m.X_0_tcp().p().y(-0.5);
  m.X_0_tcp().p().z(1e-3 * i);
  m.X_0_tcp().q().w(1.0);
  m.v_0_tcp().z(-0.125);
  for (std::size_t k = 0; k < 6; ++k) {
    m.q()[k] = 0.5 * static_cast<double>(k) + i;
    m.qd()[k] = -0.25 * static_cast<double>(k);
  }
  m.reason("sample \"" + std::to_string(i) + "\"");
}

void fill(control::ControllerStatus& m, std::uint32_t i) {
  m.seq(i);
  m.phase(control::PHASE_REACHED);
  m.reason("reached");
  m.depth(0.03125);
  m.task_names({"e1_tip_velocity", "e2_target_angle"});
  m.task_values({1.5 * i, -2.0});
  m.command({0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0 + i});
  m.cycle_time(2.5e-4);
}

template <class T>
int run(fdds::DomainParticipant* participant, const std::string& topic_name, double rate_hz,
        const fdds::DataWriterQos& wq) {
  const msgs::TypeInfo* info = msgs::find_type(typeid(T));
  fdds::TypeSupport type(info->make_type_support());
  type.register_type(participant);
  fdds::Topic* topic = participant->create_topic(topic_name, info->name, fdds::TOPIC_QOS_DEFAULT);
  fdds::Publisher* publisher = participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  fdds::DataWriter* writer = publisher->create_datawriter(topic, wq);
  if (writer == nullptr) {
    std::fprintf(stderr, "topic_test_publisher: could not create the writer\n");
    return 1;
  }
  const auto period = std::chrono::nanoseconds(static_cast<long long>(1e9 / rate_hz));
  auto next = std::chrono::steady_clock::now();
  for (std::uint32_t i = 0; !g_stop; ++i) {
    T msg;
    msg.stamp(std::chrono::duration_cast<std::chrono::nanoseconds>(
                  std::chrono::system_clock::now().time_since_epoch())
                  .count());
    fill(msg, i);
    writer->write(&msg);
    next += period;
    std::this_thread::sleep_until(next);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int domain = -1;
  std::string topic, type, read_topic;
  double rate = 20.0;
  bool reliable = false, transient_local = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "topic_test_publisher: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--domain") {
      domain = std::stoi(value());
    } else if (a == "--topic") {
      topic = value();
    } else if (a == "--type") {
      type = value();
    } else if (a == "--rate") {
      rate = std::stod(value());
    } else if (a == "--read") {
      read_topic = value();
    } else if (a == "--reliable") {
      reliable = true;
    } else if (a == "--transient-local") {
      transient_local = true;
    } else {
      std::fprintf(stderr, "topic_test_publisher: unknown argument '%s'\n", a.c_str());
      return 2;
    }
  }
  if (domain < 0 || topic.empty() || type.empty() || !(rate > 0)) {
    std::fprintf(stderr, "usage: topic_test_publisher --domain D --topic NAME --type T [--rate HZ] ...\n");
    return 2;
  }
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);

  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos pq = fdds::PARTICIPANT_QOS_DEFAULT;
  pq.name("topic_test_publisher");
  // Quick departure notice, as in deploy/qos/nsteer.xml.
  pq.wire_protocol().builtin.discovery_config.leaseDuration = eprosima::fastrtps::Duration_t(3, 0);
  pq.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod =
      eprosima::fastrtps::Duration_t(1, 0);
  fdds::DomainParticipant* participant = factory->create_participant(domain, pq);
  if (participant == nullptr) return 1;

  if (!read_topic.empty()) {
    const msgs::TypeInfo* info = msgs::find_type(typeid(system::Heartbeat));
    fdds::TypeSupport hb(info->make_type_support());
    hb.register_type(participant);
    fdds::Topic* t = participant->find_topic(read_topic, eprosima::fastrtps::Duration_t(0, 0));
    if (t == nullptr) t = participant->create_topic(read_topic, info->name, fdds::TOPIC_QOS_DEFAULT);
    participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT)
        ->create_datareader(t, fdds::DATAREADER_QOS_DEFAULT);
  }

  fdds::DataWriterQos wq = fdds::DATAWRITER_QOS_DEFAULT;
  wq.reliability().kind = reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  wq.durability().kind =
      transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  wq.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  wq.history().depth = transient_local ? 100 : 1;

  int rc = 2;
  if (type == "heartbeat") {
    rc = run<system::Heartbeat>(participant, topic, rate, wq);
  } else if (type == "robot_state") {
    rc = run<actuation::RobotState>(participant, topic, rate, wq);
  } else if (type == "controller_status") {
    rc = run<control::ControllerStatus>(participant, topic, rate, wq);
  } else {
    std::fprintf(stderr, "topic_test_publisher: unknown --type '%s'\n", type.c_str());
  }
  participant->delete_contained_entities();
  factory->delete_participant(participant);
  return rc;
}
