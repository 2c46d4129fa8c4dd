// xvert_fc_emulator's command line: every option's value, with the
// defaults it starts from (the source tree's configuration), and the
// declaration of the options on a CLI11 app, in the order --help lists
// them. The values are as given; emulator_setup.hpp checks and loads what
// they name.
#pragma once

#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

#include "xvert/link/can_transport.hpp"
#include "xvert/link/protocol.hpp"
#include "xvert/link/udp_transport.hpp"
#include "xvert/sim/experiment.hpp"

namespace xvert::emulator {

struct EmulatorOptions {
  sim::ExperimentConfig cfg;  // --gains, --vehicle, --fc-vehicle
  std::string rig_path;
  std::string bind = "127.0.0.1", server = "127.0.0.1", controller = "INDI", stats_json;
  std::uint16_t port = link::kDefaultFcPort;
  std::int64_t proc_delay_us = 0, proc_jitter_us = 0;
  std::uint64_t seed = 1, reboot_after = 0;
  double reboot_downtime_ms = 0.0;
  std::string m0_time_path;
  double duration_s = 0.0;
  int fifo = 0, cpu = -1;
  bool quiet = false, user_rx_timestamps = false;
  double summary_every_s = 0.0;
  std::string summary_jsonl;
  // The link: UDP (--bind, --port, --server) or CAN (drivers/PROTOCOL.md, "CAN mapping").
  std::string transport = "udp", can_base = "0x120";
  link::CanConfig can;  // --can-if, --can-fd; base_id and kernel_timestamps are set at the start
};

// The defaults: the configuration of the source tree at root, the HITL gains.
EmulatorOptions DefaultEmulatorOptions(const std::string& root);

void DeclareEmulatorOptions(CLI::App& app, EmulatorOptions* o);

}  // namespace xvert::emulator
