// hil_monitor's record mode: one CSV row per sample, every field of the
// IDL type, after the monitor's own receipt time. Arrays are spread over
// columns name_0, name_1, ...; a nested LatencySummary over
// name_count, name_min_ns, ... . Header and rows come from one field list
// per type (monitor_csv.cpp), so that they cannot disagree.
//
// Pure: formatting only; the app writes the files.
#pragma once

#include <cstdint>
#include <string>

#include "xvert/hil/monitor.hpp"
#include "xvert_msgs.h"  // generated

namespace xvert::hil {

// The header line of topic t's CSV (no trailing newline): "rx_mono_ns,..."
std::string CsvHeader(MonTopic t);

// Appends one row, ending in '\n'. Doubles with 17 significant digits
// (exact round trip), floats with 9.
void AppendCsvRow(const msg::SensorFrame& m, std::int64_t rx_ns, std::string* out);
void AppendCsvRow(const msg::ActuatorCommand& m, std::int64_t rx_ns, std::string* out);
void AppendCsvRow(const msg::VehicleState& m, std::int64_t rx_ns, std::string* out);
void AppendCsvRow(const msg::FcTelemetry& m, std::int64_t rx_ns, std::string* out);
void AppendCsvRow(const msg::LoopStats& m, std::int64_t rx_ns, std::string* out);
void AppendCsvRow(const msg::LinkStats& m, std::int64_t rx_ns, std::string* out);

}  // namespace xvert::hil
