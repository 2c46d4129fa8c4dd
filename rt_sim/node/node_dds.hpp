// The node's side of DDS: its participant and endpoints, and the matches
// the loop waits for before its first step.
//
//   Open          the participant, with discovery data tracked; frames,
//                 ground truth and loop statistics out, commands in; with
//                 the in-process responder its frame reader and command
//                 writer too, matched with the node's own endpoints before
//                 Open returns. All made at SCHED_FIFO
//                 NodeOptions::dds_priority, which every thread Fast DDS
//                 makes inherits; the caller's scheduling is back when Open
//                 succeeds.
//   WaitForPeers  NodeOptions::wait_for_readers frame readers and, in HITL
//                 and lockstep through a server, the server's command
//                 writer matched with the node's reader. When too few
//                 readers have matched after NodeOptions::rejoin_after_s,
//                 the participant and its endpoints are made again (a new
//                 GUID, so every authentication handshake starts afresh),
//                 until wait_timeout_s; rejoins() counts it.
//
// Frames and commands are reliable in lockstep, which needs every one
// (dds::Qos::kLockstep), else periodic; the ground truth is periodic and
// the loop statistics reliable (dds::Qos::kStats).
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "node.hpp"
#include "responder.hpp"
#include "xvert/dds/participant.hpp"
#include "xvert/rt/realtime.hpp"
#include "xvert_msgs.h"

namespace xvert::sim::node {

class NodeDds {
 public:
  // False with *error set (one line). `responder` is configured with
  // o.responder_fc when o.responder is set.
  bool Open(const NodeOptions& o, Responder* responder, std::string* error);
  bool WaitForPeers(const NodeOptions& o, Responder* responder, std::string* error);
  int rejoins() const { return rejoins_; }

  // The DDS threads run SCHED_FIFO at o.dds_priority.
  bool fifo_granted() const { return fifo_granted_; }

  const dds::Participant& participant() const { return *participant_; }
  dds::Writer<msg::SensorFrame>& frames() { return *frames_; }
  dds::Writer<msg::VehicleState>& states() { return *states_; }
  dds::Writer<msg::LoopStats>& stats() { return *stats_; }
  dds::Reader<msg::ActuatorCommand>& commands() { return *commands_; }
  // The in-process responder's endpoints (null without it).
  dds::Reader<msg::SensorFrame>* responder_frames() { return responder_frames_.get(); }
  dds::Writer<msg::ActuatorCommand>* responder_commands() { return responder_commands_.get(); }

 private:
  bool OpenResponder(const NodeOptions& o, dds::Qos stream_qos, Responder* responder, std::string* error);
  bool WaitForReaders(const NodeOptions& o, Responder* responder, std::chrono::steady_clock::time_point until,
                      std::string* error);
  void Close();  // the endpoints, then the participant

  // Declared first: held until the endpoints and the participant are gone
  // when Open fails, released at once when it succeeds.
  std::unique_ptr<rt::ScopedFifo> fifo_;
  bool fifo_granted_ = false;
  int rejoins_ = 0;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::SensorFrame>> frames_;
  std::unique_ptr<dds::Writer<msg::VehicleState>> states_;
  std::unique_ptr<dds::Writer<msg::LoopStats>> stats_;
  std::unique_ptr<dds::Reader<msg::ActuatorCommand>> commands_;
  std::unique_ptr<dds::Reader<msg::SensorFrame>> responder_frames_;
  std::unique_ptr<dds::Writer<msg::ActuatorCommand>> responder_commands_;
};

}  // namespace xvert::sim::node
