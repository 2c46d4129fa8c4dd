// The in-process responder: the portable flight controller behind DDS, in
// the node's own process. It takes each sensor frame from DDS and answers
// it with an actuator command over real DDS, as an FC behind the server
// would: the frame's sequence number and send stamp echoed, the source
// COMMAND_FC, its own send stamp on CLOCK_MONOTONIC. The step is the one
// every FC of the rig makes of a frame (xvert/fc/exchange.hpp): re-armed
// (Reset, resting on the tail) at the first frame of each run id.
// For lockstep tests, and a HITL loop without a hil_server. Not real time:
// a DDS thread of its own (thread_placement.hpp).
#pragma once

#include <atomic>
#include <cstdint>

#include "xvert/ctrl/flight_controller.hpp"
#include "xvert/fc/exchange.hpp"
#include "xvert/dds/participant.hpp"
#include "xvert_msgs.h"

namespace xvert::sim::node {

class Responder {
 public:
  // Null, or the name of the parameter the flight controller rejects.
  const char* Configure(const ctrl::FlightControllerParams& p) { return fc_.Configure(p); }

  // The thread's body: answers frames until `done` (each wait ends within
  // 20 ms, or at once on frames.Wake()).
  void Run(dds::Reader<msg::SensorFrame>& frames, dds::Writer<msg::ActuatorCommand>& commands,
           const std::atomic<bool>& done);

  std::uint64_t commands() const { return commands_; }  // written; read once Run has returned

 private:
  // The flight controller's answer to frame f, into c.
  void Answer(const msg::SensorFrame& f, msg::ActuatorCommand* c);

  ctrl::FlightController fc_;
  fc::ExchangeState exchange_;
  std::uint64_t commands_ = 0;
};

}  // namespace xvert::sim::node
