// DDS topic names of the xvert-hitl rig, exactly as listed in
// idl/xvert_msgs.idl (which also gives each topic's type, QoS and rate).
// A subscriber from another DDS vendor uses these names and the IDL.
#pragma once

#include <string_view>

namespace xvert::msg::topic {

// rt_sim -> FC side: SensorFrame, best effort, keep last 1, 200 Hz.
inline constexpr std::string_view kSensorFrame = "xvert_sensor_frame";
// FC side -> rt_sim: ActuatorCommand, best effort, keep last 1, 200 Hz.
inline constexpr std::string_view kActuatorCommand = "xvert_actuator_command";
// rt_sim ground truth: VehicleState, best effort, keep last 1, 200 Hz.
inline constexpr std::string_view kVehicleState = "xvert_vehicle_state";
// hil_server: FcTelemetry, best effort, keep last 1, 200 Hz.
inline constexpr std::string_view kFcTelemetry = "xvert_fc_telemetry";
// rt_sim: LoopStats, reliable, transient local, 1 Hz.
inline constexpr std::string_view kLoopStats = "xvert_loop_stats";
// hil_server: LinkStats, reliable, transient local, 1 Hz.
inline constexpr std::string_view kLinkStats = "xvert_link_stats";

}  // namespace xvert::msg::topic
