// A stranger on the rig's DDS domain, for the tests of what rt_sim refuses:
// it reads the public sensor frames, learns each frame's run_id and seq,
// and answers it with an ActuatorCommand of its own, exactly as a server
// would but with what it chooses:
//   --values roll    a plausible full-roll command (elevons at +-delta_max,
//                    both motors at half throttle): crashes the vehicle
//   --values nan     NaN in every field
//   --values range   elevons at 3 rad, throttles at 2 (beyond the limits)
// It uses the Fast DDS API directly, not the rig's wrapper, so that it can
// take any partition (the wrapper refuses wildcards: '*' is the point here)
// and any participant name (--name xvert_hil_server imitates the server).
// Its writer is RELIABLE, so that it matches a lockstep rig's reliable
// command reader as well as a best-effort one. Prints "written N" at exit.
//
//   xvert_test_intruder --partition P [--values roll|nan|range] [--name N]
//       [--udp-only] [--peer IP] [--domain D] [--duration S]
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <thread>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include "xvert/dds/participant.hpp"  // the rig's type support (MsgTraits) and topic names

namespace fdds = eprosima::fastdds::dds;
namespace frtps = eprosima::fastrtps::rtps;

namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop.store(true); }

int Usage(const char* why) {
  std::fprintf(stderr, "xvert_test_intruder: %s\n", why);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string partition, values = "roll", name = "xvert_intruder", peer;
  bool udp_only = false;
  int domain = 0;
  double duration_s = 120.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string { return i + 1 < argc ? argv[++i] : std::string(); };
    if (a == "--partition") partition = next();
    else if (a == "--values") values = next();
    else if (a == "--name") name = next();
    else if (a == "--peer") peer = next();
    else if (a == "--domain") domain = std::stoi(next());
    else if (a == "--duration") duration_s = std::stod(next());
    else if (a == "--udp-only") udp_only = true;
    else return Usage(("unknown option " + a).c_str());
  }
  if (values != "roll" && values != "nan" && values != "range") return Usage("--values roll|nan|range");
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);

  fdds::DomainParticipantQos pq;
  pq.name(name);
  pq.transport().use_builtin_transports = false;
  if (!udp_only)
    pq.transport().user_transports.push_back(std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
  pq.transport().user_transports.push_back(std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
  if (!peer.empty()) {
    frtps::Locator_t loc(LOCATOR_KIND_UDPv4, 0);
    if (!frtps::IPLocator::setIPv4(loc, peer)) return Usage("--peer: an IPv4 address");
    pq.wire_protocol().builtin.initialPeersList.push_back(loc);
  }
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipant* p = factory->create_participant(domain, pq);
  if (!p) return Usage("cannot create a participant");
  fdds::TypeSupport frame_type(new xvert::dds::MsgTraits<xvert::msg::SensorFrame>::PubSubType());
  fdds::TypeSupport command_type(new xvert::dds::MsgTraits<xvert::msg::ActuatorCommand>::PubSubType());
  frame_type.register_type(p);
  command_type.register_type(p);
  fdds::Topic* frames = p->create_topic(std::string(xvert::msg::topic::kSensorFrame), frame_type.get_type_name(),
                                        fdds::TOPIC_QOS_DEFAULT);
  fdds::Topic* commands = p->create_topic(std::string(xvert::msg::topic::kActuatorCommand),
                                          command_type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  fdds::PublisherQos pubq;
  pubq.partition().push_back(partition.c_str());
  fdds::SubscriberQos subq;
  subq.partition().push_back(partition.c_str());
  fdds::Publisher* pub = p->create_publisher(pubq);
  fdds::Subscriber* sub = p->create_subscriber(subq);
  fdds::DataWriterQos wq = fdds::DATAWRITER_QOS_DEFAULT;
  wq.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  wq.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  wq.history().depth = 8;
  wq.data_sharing().off();
  fdds::DataReaderQos rq = fdds::DATAREADER_QOS_DEFAULT;
  rq.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  rq.history().depth = 64;
  rq.data_sharing().off();
  fdds::DataWriter* w = pub ? pub->create_datawriter(commands, wq) : nullptr;
  fdds::DataReader* r = sub ? sub->create_datareader(frames, rq) : nullptr;
  if (!w || !r) return Usage("cannot create the endpoints");

  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::uint64_t written = 0, frames_seen = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(duration_s);
  xvert::msg::SensorFrame f;
  fdds::SampleInfo info;
  while (!g_stop.load() && std::chrono::steady_clock::now() < until) {
    if (r->take_next_sample(&f, &info) != ReturnCode_t::RETCODE_OK) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
      continue;
    }
    if (!info.valid_data) continue;
    ++frames_seen;
    xvert::msg::ActuatorCommand c;
    c.run_id(f.run_id());
    c.frame_seq(f.seq());
    c.frame_send_mono_ns(f.send_mono_ns());
    c.send_mono_ns(f.send_mono_ns());
    c.source(xvert::msg::COMMAND_FC);
    if (values == "roll") {
      c.delta_right_rad(0.681f);
      c.delta_left_rad(-0.681f);
      c.tau_right(0.5f);
      c.tau_left(0.5f);
      c.delta_a_rad(0.681f);
      c.tau_t(0.5f);
    } else if (values == "nan") {
      c.delta_right_rad(nan);
      c.delta_left_rad(nan);
      c.tau_right(nan);
      c.tau_left(nan);
      c.delta_a_rad(nan);
      c.delta_e_rad(nan);
      c.tau_r(nan);
      c.tau_t(nan);
    } else {
      c.delta_right_rad(3.0f);
      c.delta_left_rad(-3.0f);
      c.tau_right(2.0f);
      c.tau_left(2.0f);
    }
    if (w->write(&c)) ++written;
  }
  std::printf("frames %llu written %llu\n", static_cast<unsigned long long>(frames_seen),
              static_cast<unsigned long long>(written));
  p->delete_contained_entities();
  factory->delete_participant(p);
  return 0;
}
