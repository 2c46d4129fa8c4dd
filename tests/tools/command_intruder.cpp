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
// With --blind it does not wait for frames (a stranger without credentials
// gets none from a secure rig): it writes a command every 5 ms, answering
// the last frame it saw if any (run id and seq), else run 0.
//
// With --write frames it is a stranger simulator instead: it publishes
// sensor frames of its own at 200 Hz (run id 4242; a vehicle at rest in
// hover attitude, which an FC answers), for a server to answer or not; it
// prints "frames 0 written N". With --read-commands-after S as well, it
// makes a command reader S seconds after its frame writer has matched a
// reader (a simulator whose reader comes late) and prints "commands N
// first for frame F" (F: the lowest frame seq of run 4242 among the
// commands it got; -1 with none).
//
// Credentials (DDS Security, hil_server/README.md): none by default, a
// participant that cannot authenticate. With --security-dir DIR --role R it
// authenticates with role R's identity from the rig's files (e.g. monitor:
// a real credential that grants no writing). A writer that the
// permissions refuse cannot be created: it prints "denied: <topic>" and
// exits 3.
//
//   xvert_test_intruder --partition P [--values roll|nan|range] [--name N]
//       [--write commands|frames [--read-commands-after S]] [--blind]
//       [--security-dir DIR --role R] [--udp-only] [--peer IP] [--domain D] [--duration S]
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
#include <fastdds/dds/log/Log.hpp>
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
  std::string partition, values = "roll", name = "xvert_intruder", peer, write = "commands";
  xvert::dds::DdsConfig::Security security;
  bool udp_only = false, blind = false;
  int domain = 0;
  double duration_s = 120.0, read_commands_after_s = -1.0;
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
    else if (a == "--write") write = next();
    else if (a == "--blind") blind = true;
    else if (a == "--read-commands-after") read_commands_after_s = std::stod(next());
    else if (a == "--security-dir") security.directory = next();
    else if (a == "--role") security.role = next();
    else return Usage(("unknown option " + a).c_str());
  }
  if (values != "roll" && values != "nan" && values != "range") return Usage("--values roll|nan|range");
  if (write != "commands" && write != "frames") return Usage("--write commands|frames");
  security.enabled = !security.directory.empty();
  if (security.enabled != !security.role.empty()) return Usage("--security-dir and --role go together");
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
  if (security.enabled) {
    std::string why;
    const auto props = xvert::dds::SecurityProperties(security, &why);
    if (props.empty()) return Usage(why.c_str());
    for (const auto& [k, v] : props) pq.properties().properties().emplace_back(k, v);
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
  if (!pub || !sub) return Usage("cannot create the publisher and subscriber");
  if (write == "frames") {
    wq.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    fdds::DataWriter* fw = pub->create_datawriter(frames, wq);
    if (!fw) {
      // Fast DDS's log thread writes its refusal to stdout too: let it finish
    // first, so that this line stands on a line of its own.
    fdds::Log::Flush();
    std::printf("denied: %s\n", std::string(xvert::msg::topic::kSensorFrame).c_str());
      std::fflush(stdout);
      p->delete_contained_entities();
      factory->delete_participant(p);
      return 3;
    }
    std::uint64_t written = 0;
    const auto start = std::chrono::steady_clock::now();
    const auto until = start + std::chrono::duration<double>(duration_s);
    xvert::msg::SensorFrame f;
    f.run_id(4242);
    // At rest in hover attitude (nose up): a frame the FC accepts.
    f.acc_mps2({-9.81f, 0.0f, 0.0f});
    f.q_ref({0.70710678f, 0.0f, 0.70710678f, 0.0f});
    f.sonar_m(0.1f);
    // The late command reader: best effort (it matches the real-time
    // server's writer), deep enough for every command of the run.
    fdds::DataReader* late = nullptr;
    std::chrono::steady_clock::time_point read_at{};
    bool have_read_at = false;
    fdds::DataReaderQos lq = rq;
    lq.history().depth = 5000;
    lq.resource_limits().max_samples = 5000;
    lq.resource_limits().max_samples_per_instance = 5000;
    for (std::uint32_t seq = 0; !g_stop.load() && std::chrono::steady_clock::now() < until; ++seq) {
      if (read_commands_after_s >= 0.0 && !late) {
        fdds::PublicationMatchedStatus m;
        if (!have_read_at && fw->get_publication_matched_status(m) == ReturnCode_t::RETCODE_OK && m.current_count > 0) {
          have_read_at = true;
          read_at = std::chrono::steady_clock::now() +
                    std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                        std::chrono::duration<double>(read_commands_after_s));
        }
        if (have_read_at && std::chrono::steady_clock::now() >= read_at) {
          late = sub->create_datareader(commands, lq);
          if (!late) return Usage("cannot create the command reader");
        }
      }
      f.seq(seq);
      f.sim_time_s(seq * 0.005);
      f.send_mono_ns(static_cast<std::uint64_t>(
          std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
              .count()));
      if (fw->write(&f)) ++written;
      std::this_thread::sleep_until(start + std::chrono::microseconds(5000) * (seq + 1));
    }
    std::printf("frames 0 written %llu\n", static_cast<unsigned long long>(written));
    if (read_commands_after_s >= 0.0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the last commands' way back
      std::uint64_t got = 0;
      long long first = -1;
      xvert::msg::ActuatorCommand c;
      fdds::SampleInfo ci;
      while (late && late->take_next_sample(&c, &ci) == ReturnCode_t::RETCODE_OK) {
        if (!ci.valid_data || c.run_id() != 4242) continue;
        ++got;
        if (first < 0 || static_cast<long long>(c.frame_seq()) < first) first = static_cast<long long>(c.frame_seq());
      }
      std::printf("commands %llu first for frame %lld\n", static_cast<unsigned long long>(got), first);
    }
    p->delete_contained_entities();
    factory->delete_participant(p);
    return 0;
  }
  fdds::DataWriter* w = pub->create_datawriter(commands, wq);
  if (!w) {
    // Fast DDS's log thread writes its refusal to stdout too: let it finish
    // first, so that this line stands on a line of its own.
    fdds::Log::Flush();
    std::printf("denied: %s\n", std::string(xvert::msg::topic::kActuatorCommand).c_str());
    std::fflush(stdout);
    p->delete_contained_entities();
    factory->delete_participant(p);
    return 3;
  }
  fdds::DataReader* r = sub->create_datareader(frames, rq);
  if (!r) return Usage("cannot create the frame reader");

  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::uint64_t written = 0, frames_seen = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(duration_s);
  xvert::msg::SensorFrame f;
  fdds::SampleInfo info;
  while (!g_stop.load() && std::chrono::steady_clock::now() < until) {
    if (blind) {
      std::this_thread::sleep_for(std::chrono::microseconds(5000));
      while (r->take_next_sample(&f, &info) == ReturnCode_t::RETCODE_OK)
        if (info.valid_data) ++frames_seen;
    } else {
      if (r->take_next_sample(&f, &info) != ReturnCode_t::RETCODE_OK) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        continue;
      }
      if (!info.valid_data) continue;
      ++frames_seen;
    }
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
