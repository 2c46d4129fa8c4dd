#include "node_dds.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include "xvert/msg/topics.hpp"

namespace xvert::sim::node {

namespace {

using std::chrono::milliseconds;

// The command reader keeps this many samples, not the profile's 1 (or
// lockstep's 8): commands that arrive together (a stranger's beside the
// server's, or a burst after a stall) must all reach the check, so that a
// refused writer cannot push the server's command out of the history
// (64 was not enough: three strangers answering every lockstep frame, about
// 1600 commands a second, filled it in about one run in ten).
constexpr int kCommandReaderDepth = 512;

// Until `until`: a participant of the server role that reads frames and
// writes commands in this partition.
bool WaitForServer(const dds::Participant& p, std::chrono::steady_clock::time_point until) {
  const auto has = [](const std::vector<std::string>& v, std::string_view t) {
    return std::find(v.begin(), v.end(), t) != v.end();
  };
  for (;;) {
    for (const dds::DiscoveredParticipant& d : p.Discovered())
      if (d.name == dds::role::kServer && has(d.reads, msg::topic::kSensorFrame) &&
          has(d.writes, msg::topic::kActuatorCommand))
        return true;
    if (std::chrono::steady_clock::now() >= until) return false;
    std::this_thread::sleep_for(milliseconds(10));
  }
}

// "60", "2.5": a duration in seconds as the user gave it.
std::string Seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", s);
  return b;
}

// Who reads frames, for the error when too few matched: each participant
// discovered with a frame reader in this partition, matched with our
// writer or not, e.g. "matched: xvert_hil_monitor 01.., xvert_hil_server
// 01..; discovered, not matched: none". (With DDS Security a participant is
// discovered once it has authenticated; one that never did is in neither.)
std::string FrameReaders(const dds::Participant& p, const dds::Writer<msg::SensorFrame>& frames) {
  const std::vector<std::string> matched = frames.MatchedParticipants();
  std::string yes, no;
  for (const dds::DiscoveredParticipant& d : p.Discovered()) {
    if (std::find(d.reads.begin(), d.reads.end(), msg::topic::kSensorFrame) == d.reads.end()) continue;
    std::string& to = std::binary_search(matched.begin(), matched.end(), d.guid_prefix) ? yes : no;
    to += (to.empty() ? "" : ", ") + d.name + " " + d.guid_prefix;
  }
  return "matched: " + (yes.empty() ? std::string("none") : yes) +
         "; discovered, not matched: " + (no.empty() ? std::string("none") : no);
}

}  // namespace

bool NodeDds::Open(const NodeOptions& o, Responder* responder, std::string* error) {
  // Every thread Fast DDS makes for the participant and its endpoints
  // inherits this thread's scheduling: SCHED_FIFO at dds_priority, so that
  // a command reaches the loop's reader on time on a busy machine.
  fifo_ = std::make_unique<rt::ScopedFifo>(o.dds_priority);
  fifo_granted_ = o.dds_priority > 0 && fifo_->granted();
  std::string err;
  // Discovery data: which participant wrote a command (the server's role,
  // command_writer_gate.hpp), and which role a frame reader has.
  dds::DdsConfig dds_config = o.dds;
  dds_config.track_discovery = true;
  participant_ = dds::Participant::Create(dds_config, &err);
  if (!participant_) {
    *error = "DDS participant: " + err;
    return false;
  }
  // Lockstep needs every frame and command: reliable streams (dds::Qos).
  const dds::Qos stream_qos = o.loop.mode == Mode::kLockstep ? dds::Qos::kLockstep : dds::Qos::kPeriodic;
  frames_ = participant_->MakeWriter<msg::SensorFrame>(msg::topic::kSensorFrame, stream_qos, &err);
  states_ =
      frames_ ? participant_->MakeWriter<msg::VehicleState>(msg::topic::kVehicleState, dds::Qos::kPeriodic, &err)
              : nullptr;
  stats_ = states_ ? participant_->MakeWriter<msg::LoopStats>(msg::topic::kLoopStats, dds::Qos::kStats, &err) : nullptr;
  commands_ = stats_ ? participant_->MakeReader<msg::ActuatorCommand>(msg::topic::kActuatorCommand, stream_qos, &err,
                                                                      kCommandReaderDepth)
                     : nullptr;
  if (!commands_) {
    *error = "DDS endpoints: " + err;
    return false;
  }
  if (o.responder && !OpenResponder(o, stream_qos, responder, error)) return false;
  fifo_.reset();  // the DDS threads are made
  return true;
}

bool NodeDds::OpenResponder(const NodeOptions& o, dds::Qos stream_qos, Responder* responder, std::string* error) {
  if (const char* e = responder->Configure(o.responder_fc)) {
    *error = std::string("responder flight controller parameter '") + e + "' is invalid";
    return false;
  }
  std::string err;
  responder_frames_ = participant_->MakeReader<msg::SensorFrame>(msg::topic::kSensorFrame, stream_qos, &err);
  responder_commands_ =
      responder_frames_
          ? participant_->MakeWriter<msg::ActuatorCommand>(msg::topic::kActuatorCommand, stream_qos, &err)
          : nullptr;
  if (!responder_commands_) {
    *error = "DDS responder endpoints: " + err;
    return false;
  }
  // The loop must not start before the command path exists, or lockstep
  // would count the discovery time as timeouts.
  // With DDS Security even the participant's own endpoints exchange
  // crypto tokens before they match: slower on a loaded host.
  const milliseconds own(o.dds.security.enabled ? 30000 : 5000);
  if (!frames_->WaitForMatch(1, own) || !commands_->WaitForMatch(1, own)) {
    *error = "DDS: the in-process responder did not match within " + std::to_string(own.count() / 1000) + " s";
    return false;
  }
  return true;
}

void NodeDds::Close() {
  responder_commands_.reset();
  responder_frames_.reset();
  commands_.reset();
  stats_.reset();
  states_.reset();
  frames_.reset();
  participant_.reset();
}

bool NodeDds::WaitForReaders(const NodeOptions& o, Responder* responder,
                             std::chrono::steady_clock::time_point until, std::string* error) {
  const int want = o.wait_for_readers + (o.responder ? 1 : 0);
  const milliseconds rejoin_after(static_cast<std::int64_t>(o.rejoin_after_s * 1000.0));
  for (;;) {
    const auto left = std::chrono::duration_cast<milliseconds>(until - std::chrono::steady_clock::now());
    const bool last = o.rejoin_after_s <= 0.0 || left <= rejoin_after;
    if (frames_->WaitForMatch(want, std::max(last ? left : rejoin_after, milliseconds(0)))) return true;
    if (last) {
      *error = "DDS: fewer than " + std::to_string(o.wait_for_readers) + " frame readers matched within " +
               Seconds(o.wait_timeout_s) + " s (" + FrameReaders(*participant_, *frames_) + ")" +
               (rejoins_ > 0 ? ", after joining the domain " + std::to_string(rejoins_ + 1) + " times" : "");
      return false;
    }
    // A pair of secure participants that has not authenticated by now
    // stays so (seen with Fast DDS 2.9 when many start at once; the cause
    // inside it is not found: hil_server/README.md). A new participant, a
    // new GUID, starts every handshake afresh; nothing has been written
    // yet, so the run loses nothing.
    std::fprintf(stderr,
                 "xvert_rt_sim: fewer than %d frame readers matched after %s s (%s): joining the domain again "
                 "as a new participant\n",
                 o.wait_for_readers, Seconds(o.rejoin_after_s).c_str(), FrameReaders(*participant_, *frames_).c_str());
    ++rejoins_;
    Close();
    if (!Open(o, responder, error)) return false;
  }
}

bool NodeDds::WaitForPeers(const NodeOptions& o, Responder* responder, std::string* error) {
  if (o.wait_for_readers <= 0) return true;
  const auto until =
      std::chrono::steady_clock::now() + milliseconds(static_cast<std::int64_t>(o.wait_timeout_s * 1000.0));
  if (!WaitForReaders(o, responder, until, error)) return false;
  // HITL and lockstep through a server: one of them must be the server's,
  // with its command writer, or the first frames go unanswered.
  if (o.loop.mode == Mode::kSil || o.responder) return true;
  if (!WaitForServer(*participant_, until)) {
    *error = "DDS: " + std::to_string(o.wait_for_readers) + " frame readers matched, but no " +
             std::string(dds::role::kServer) + " reading frames and writing commands in partition '" +
             o.dds.partition + "' within " + Seconds(o.wait_timeout_s) + " s";
    return false;
  }
  // Seen in discovery is not yet matched: with DDS Security the command
  // writer pairs with our reader only after the crypto tokens are
  // exchanged, and a command written before that is lost (a lockstep
  // timeout, seconds after the handshake on a loaded host).
  const auto left = std::chrono::duration_cast<milliseconds>(until - std::chrono::steady_clock::now());
  if (!commands_->WaitForMatch(1, std::max(left, milliseconds(0)))) {
    *error = "DDS: the " + std::string(dds::role::kServer) + " is there, but its command writer did not match " +
             "rt_sim's command reader within " + Seconds(o.wait_timeout_s) + " s";
    return false;
  }
  // Our reader matches once it has the writer's crypto tokens, the
  // server's writer once it has ours: the two sides pair separately,
  // and a command written before the writer's side has paired is lost
  // (seen: a lockstep timeout at frame 0). A second for the other side.
  if (o.dds.security.enabled) std::this_thread::sleep_for(milliseconds(1000));
  return true;
}

}  // namespace xvert::sim::node
