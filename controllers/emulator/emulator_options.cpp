#include "emulator_options.hpp"

namespace xvert::emulator {
namespace {

// The FC itself: its gains, its vehicle, its processing time and reboots.
void DeclareFcOptions(CLI::App& app, EmulatorOptions* o) {
  app.add_option("--controller", o->controller, "BNC, NDI or INDI");
  app.add_option("--gains", o->cfg.gains_path, "gain preset (config/gains/*.yaml; default hitl); its dt_s must be "
                                               "the rig's loop period");
  app.add_option("--rig", o->rig_path, "the rig (its loop.rate_hz is the rate the frames come at)");
  app.add_option("--vehicle", o->cfg.vehicle_path, "vehicle parameters (Appendix A)");
  app.add_option("--fc-vehicle", o->cfg.fc_vehicle_path,
                 "the vehicle as this flight controller knows it, the source of its model (default: --vehicle)");
  app.add_option("--proc-delay-us", o->proc_delay_us, "minimum receive-to-send time [us] (0: as fast as possible)")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1'000'000}));
  app.add_option("--proc-jitter-us", o->proc_jitter_us, "extra receive-to-send time, uniform in [0, J) [us]")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1'000'000}));
  app.add_option("--seed", o->seed, "seed of the processing-time jitter");
  app.add_option("--m0-time", o->m0_time_path,
                 "delay each reply by the modelled Cortex-M0+ time of the same step of the benchmark flight, from "
                 "this table (scripts/firmware_cycles.sh: build/firmware_cycles/m0_time_<controller>.csv); added to "
                 "--proc-delay-us and --proc-jitter-us");
  app.add_option("--reboot-after", o->reboot_after, "simulate a reboot after every N replies since boot (0: never)");
  app.add_option("--reboot-downtime-ms", o->reboot_downtime_ms, "after a simulated reboot, ignore frames for this long");
}

// The run: its length, its thread, what it writes.
void DeclareRunOptions(CLI::App& app, EmulatorOptions* o) {
  app.add_option("--duration", o->duration_s, "run for S seconds (0: until SIGINT or SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--fifo", o->fifo, "run the loop SCHED_FIFO at this priority, with mlockall (0: SCHED_OTHER)")
      ->check(CLI::Range(0, 99));
  app.add_option("--cpu", o->cpu, "pin the loop to this CPU (-1: not pinned)");
  app.add_flag("--user-rx-timestamps", o->user_rx_timestamps,
               "time from recvmsg's return instead of the kernel's receive stamp");
  app.add_flag("--quiet", o->quiet, "no start-up line and no per-drop lines (the summary is still printed)");
  app.add_option("--stats-json", o->stats_json, "write the counters and the processing-time percentiles here on exit");
  app.add_option("--summary-every-s", o->summary_every_s, "a soak summary line every S seconds (0: none)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--summary-jsonl", o->summary_jsonl, "the soak summaries as JSON lines here");
}

}  // namespace

EmulatorOptions DefaultEmulatorOptions(const std::string& root) {
  EmulatorOptions o;
  o.cfg = sim::DefaultExperimentConfig(root);
  o.cfg.gains_path = root + "/config/gains/hitl.yaml";
  o.rig_path = root + "/config/rig.yaml";
  o.can.interface = "can0";
  return o;
}

void DeclareEmulatorOptions(CLI::App& app, EmulatorOptions* o) {
  app.add_option("--bind", o->bind, "local IPv4 address to listen on");
  app.add_option("--port", o->port, "local UDP port");
  app.add_option("--server", o->server, "the only accepted source address (replies go to each valid downlink's "
                                        "source); '' accepts any");
  DeclareFcOptions(app, o);
  DeclareRunOptions(app, o);
  app.add_option("--transport", o->transport, "the FC link: udp | can")->check(CLI::IsMember({"udp", "can"}));
  app.add_option("--can-if", o->can.interface, "CAN: the SocketCAN interface (e.g. can0, vcan0)");
  app.add_flag("--can-fd", o->can.fd, "CAN: CAN FD frames instead of classic 8-byte frames");
  app.add_option("--can-base-id", o->can_base, "CAN: the rig's base id, even (downlink base, uplink base + 1)");
}

}  // namespace xvert::emulator
