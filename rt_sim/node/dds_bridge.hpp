// The plain data of the queues (messages.hpp) to and from the generated DDS
// types, field by field, same units: each pod the loop hands over to its
// DDS sample, and an actuator command from DDS to its pod. Called by the
// DDS threads only; the real-time loop sees nothing but the pods.
#pragma once

#include "messages.hpp"
#include "xvert_msgs.h"

namespace xvert::sim::node {

msg::SensorFrame ToMsg(const FramePod& p);
msg::VehicleState ToMsg(const StatePod& p);
msg::LoopStats ToMsg(const LoopStatsPod& p);
CommandPod FromMsg(const msg::ActuatorCommand& m);

}  // namespace xvert::sim::node
