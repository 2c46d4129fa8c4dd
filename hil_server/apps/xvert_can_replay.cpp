// xvert_can_replay: the FC link's latency report from a candump log of both
// directions (`candump -l can0` on a rig, or xvert_hil_server
// --candump-log): the frames are reassembled and decoded as the live CAN link
// does, and the exchanges classified as the server does (can_replay.hpp).
#include <cinttypes>
#include <cstdio>
#include <fstream>
#include <string>

#include <CLI/CLI.hpp>

#include "xvert/hil/can_replay.hpp"

int main(int argc, char** argv) {
  namespace hil = xvert::hil;
  CLI::App app{"Replays a candump log of the FC link over CAN and prints the HIL server's latency report"};
  std::string path, iface, base = "0x120", json_path, log_path;
  double late_ms = 5.0, lost_ms = 100.0, rate_hz = 200.0;
  app.add_option("log", path, "candump -l log file ('-': standard input)")->required();
  app.add_option("--iface", iface, "only this interface's lines (default: all)");
  app.add_option("--can-base-id", base, "the rig's base id (downlink base, uplink base + 1)");
  app.add_option("--late-ms", late_ms, "a reply later than this is late (one simulator period)");
  app.add_option("--lost-ms", lost_ms, "a frame without a reply after this is lost");
  app.add_option("--rate-hz", rate_hz, "the loop rate, written in the latency log's first line");
  app.add_option("--report-json", json_path, "the report as JSON");
  app.add_option("--latency-log", log_path, "CSV, one row per exchange (the server's latency log columns)");
  CLI11_PARSE(app, argc, argv);

  hil::CanReplayOptions o;
  try {
    std::size_t used = 0;
    o.base_id = static_cast<std::uint32_t>(std::stoul(base, &used, 0));
    if (used != base.size()) throw std::invalid_argument(base);
  } catch (const std::exception&) {
    std::fprintf(stderr, "xvert_can_replay: --can-base-id '%s' is not a number\n", base.c_str());
    return 2;
  }
  if (!xvert::link::IsValidCanBaseId(o.base_id)) {
    std::fprintf(stderr, "xvert_can_replay: --can-base-id 0x%X must be even and at most 0x7FE\n", o.base_id);
    return 2;
  }
  o.iface = iface;
  o.monitor.late_after_ns = static_cast<std::int64_t>(late_ms * 1e6);
  o.monitor.lost_after_ns = static_cast<std::int64_t>(lost_ms * 1e6);
  if (o.monitor.late_after_ns <= 0 || o.monitor.lost_after_ns <= o.monitor.late_after_ns) {
    std::fprintf(stderr, "xvert_can_replay: need 0 < --late-ms (%g) < --lost-ms (%g)\n", late_ms, lost_ms);
    return 2;
  }

  hil::CanReplayResult r;
  if (path == "-") {
    r = hil::ReplayCandump(std::cin, "<stdin>", o);
  } else {
    std::ifstream in(path);
    if (!in) {
      std::fprintf(stderr, "xvert_can_replay: %s: cannot open\n", path.c_str());
      return 2;
    }
    r = hil::ReplayCandump(in, path, o);
  }
  std::fputs(hil::FormatCanReplayReport(path, o, r).c_str(), stdout);
  if (!json_path.empty()) {
    std::ofstream out(json_path);
    out << hil::CanReplayJson(o, r);
    if (!out) {
      std::fprintf(stderr, "xvert_can_replay: %s: cannot write the report\n", json_path.c_str());
      return 2;
    }
  }
  if (!log_path.empty()) {
    std::FILE* f = std::fopen(log_path.c_str(), "w");
    if (f == nullptr) {
      std::fprintf(stderr, "xvert_can_replay: %s: cannot open for writing\n", log_path.c_str());
      return 2;
    }
    std::fprintf(f, "# xvert latency log v1; rig candump:%s; partition -; rate_hz %g; late_ms %g; lost_ms %g\n",
                 path.c_str(), rate_hz, late_ms, lost_ms);
    std::fputs("run_id,seq,send_ns,rx_ns,rtt_ns,fc_ns,network_ns,class,out_of_order,boot_id,kernel_timestamp\n", f);
    for (const hil::CanReplayExchange& x : r.exchanges) {
      std::fprintf(f, "%u,%u,%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64 ",%s,%d,%u,0\n", x.run_id, x.seq,
                   x.send_ns, x.rx_ns, x.rtt_ns, x.fc_ns, x.lost ? 0 : x.rtt_ns - x.fc_ns,
                   x.lost ? "lost" : hil::ToString(x.cls), x.out_of_order ? 1 : 0, x.boot_id);
    }
    if (std::fclose(f) != 0) {
      std::fprintf(stderr, "xvert_can_replay: %s: write failed\n", log_path.c_str());
      return 2;
    }
  }
  // Malformed lines are reported, and fail the run: a log that does not
  // parse whole is not a measurement.
  return r.bad_lines == 0 ? 0 : 1;
}
