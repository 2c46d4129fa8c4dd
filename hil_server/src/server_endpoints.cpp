#include "server_endpoints.hpp"

#include "xvert/msg/topics.hpp"

namespace xvert::hil {

bool ServerEndpoints::Open(const ServerOptions& o, std::string* error) {
  std::string err;
  FcLinkConfig link_cfg;
  link_cfg.transport = o.transport;
  link_cfg.udp = o.udp;
  link_cfg.can = o.can;
  link_cfg.candump_log_path = o.candump_log_path;
  fc = FcLink::Open(link_cfg, &err);
  if (!fc) {
    *error = "FC link: " + err;
    return false;
  }
  // Fast DDS's threads inherit this thread's scheduling while the
  // participant and its endpoints are made.
  dds_fifo = std::make_unique<rt::ScopedFifo>(o.dds_priority);
  dds_priority_granted = o.dds_priority > 0 && dds_fifo->granted();
  participant = dds::Participant::Create(o.dds, &err);
  if (!participant) {
    *error = "DDS participant: " + err;
    return false;
  }
  const dds::Qos stream_qos = o.reliable_streams ? dds::Qos::kLockstep : dds::Qos::kPeriodic;
  frames = participant->MakeReader<msg::SensorFrame>(msg::topic::kSensorFrame, stream_qos, &err);
  commands =
      frames ? participant->MakeWriter<msg::ActuatorCommand>(msg::topic::kActuatorCommand, stream_qos, &err) : nullptr;
  telemetry =
      commands ? participant->MakeWriter<msg::FcTelemetry>(msg::topic::kFcTelemetry, dds::Qos::kPeriodic, &err)
               : nullptr;
  link_stats =
      telemetry ? participant->MakeWriter<msg::LinkStats>(msg::topic::kLinkStats, dds::Qos::kStats, &err) : nullptr;
  if (!link_stats) {
    *error = "DDS endpoints: " + err;
    return false;
  }
  dds_fifo.reset();
  return true;
}

void ServerEndpoints::FinishLink(const ServerOptions& o, ServerResult* r) {
  fc->Finish();  // the candump log, if any, is complete from here
  const FcLinkCounters c = fc->counters();
  r->rejected_source = c.rejected_source;
  r->send_failed = c.send_failed;
  r->transport = o.transport;
  r->link_description = fc->Describe();
  r->rejected_fragments = c.rejected_fragments;
  r->can = c.can;
}

}  // namespace xvert::hil
