// The server's two sides, made before any of its threads: the FC link
// (FcLink: UDP or CAN) and the DDS participant with its endpoints:
//   frames      SensorFrame      reader  Qos::kLockstep with reliable_streams,
//   commands    ActuatorCommand  writer  else Qos::kPeriodic
//   telemetry   FcTelemetry      writer  Qos::kPeriodic
//   link_stats  LinkStats        writer  Qos::kStats
// Fast DDS's threads inherit the making thread's scheduling, so the
// participant and its endpoints are made under rt::ScopedFifo at
// dds_priority (0: SCHED_OTHER), left once they exist.
//
// Destroyed in reverse: the endpoints before their participant, the FC
// link last.
#pragma once

#include <memory>
#include <string>

#include "xvert/dds/participant.hpp"
#include "xvert/hil/fc_link.hpp"
#include "xvert/hil/server.hpp"
#include "xvert/rt/realtime.hpp"
#include "xvert_msgs.h"

namespace xvert::hil {

struct ServerEndpoints {
  // False, with the reason ("FC link: ...", "DDS participant: ...", "DDS
  // endpoints: ..."), when one cannot be made.
  bool Open(const ServerOptions& o, std::string* error);
  // The link's final counters into r (after both link threads stopped):
  // rejected_source, send_failed, rejected_fragments, can, the transport
  // and its description. The candump log, if any, is complete from here.
  void FinishLink(const ServerOptions& o, ServerResult* r);

  std::unique_ptr<FcLink> fc;
  bool dds_priority_granted = false;  // the DDS threads run SCHED_FIFO at dds_priority
  std::unique_ptr<rt::ScopedFifo> dds_fifo;
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<dds::Reader<msg::SensorFrame>> frames;
  std::unique_ptr<dds::Writer<msg::ActuatorCommand>> commands;
  std::unique_ptr<dds::Writer<msg::FcTelemetry>> telemetry;
  std::unique_ptr<dds::Writer<msg::LinkStats>> link_stats;
};

}  // namespace xvert::hil
