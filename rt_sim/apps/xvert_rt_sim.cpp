// xvert_rt_sim: the real-time simulator node. Flies the maneuver on a
// SCHED_FIFO loop at the gain preset's rate, publishes what the sensors see
// over DDS and flies on the commands it receives (or on its own SIL
// controller), and reports its own timing as carefully as cyclictest.
//
// Modes: sil (controller in process), hitl (commands from DDS, zero-order
// hold), lockstep (waits, with a timeout, for the command answering each
// frame: deterministic). SIGINT/SIGTERM end the run cleanly: the report and
// every log are written, nothing queued is lost.
//
// Exit status: 0; 2 bad input or set-up failure; 3 the failsafe stopped the
// run (loop.failsafe stop); 4 rows were lost (ground truth dropped or not
// written, summary lines not written: the report says which).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "node.hpp"
#include "xvert/rig/rig_config.hpp"
#include "xvert/rig/security_flags.hpp"
#include "xvert/rt/stop_signal.hpp"
#include "xvert/sim/experiment.hpp"

namespace {

namespace sim = xvert::sim;
namespace node = xvert::sim::node;
using xvert::ctrl::ControllerKind;

// The command line, as given; each rig setting it may override is left at
// its "not given" value (negative, zero or empty) when it is not.
struct Args {
  explicit Args(const std::string& root) : cfg(sim::DefaultExperimentConfig(root)), rig_path(root + "/config/rig.yaml") {}
  sim::ExperimentConfig cfg;
  std::string rig_path;
  std::string mode_name = "sil", controller = "INDI", report_json, truth_csv;
  std::uint64_t seed = 1;
  double duration_s = 0.0;
  bool no_noise = false, no_realtime = false, responder = false, quiet = false, no_shm = false;
  int priority = -1, cpu = -2, domain = -1, wait_readers = 0;
  double lockstep_timeout_ms = 0.0;
  std::string partition, rig_name;
  bool partition_given = false;  // --partition, even an empty one
  double virtual_loss = 0.0;
  std::vector<std::string> peers;
  bool no_security = false;
  std::string security_dir;
  double wait_timeout_s = -1.0;
  double rejoin_after_s = -1.0;
  bool soak = false;
  double summary_every_s = 0.0, truth_max_mb = 0.0, linger_s = -1.0;
  int truth_keep = 4;
  std::string summary_jsonl;
  std::string apply_name, compute_spec, virtual_delay_spec;
  std::uint64_t delay_seed = 7, compute_seed = 11;
  std::string failsafe_name;
  int stale_after = 0;
  int dds_priority = -1;
};

// What flies: the mode, the controller, the experiment's files.
void DeclareExperiment(CLI::App& app, Args* a) {
  app.add_option("--mode", a->mode_name, "sil | hitl | lockstep")->check(CLI::IsMember({"sil", "hitl", "lockstep"}));
  app.add_option("--controller", a->controller, "SIL / responder controller: BNC, NDI or INDI");
  app.add_option("--vehicle", a->cfg.vehicle_path, "vehicle and sensor parameters");
  app.add_option("--fc-vehicle", a->cfg.fc_vehicle_path,
                 "the vehicle as the SIL / responder controller knows it: its model (default: --vehicle)");
  app.add_option("--gains", a->cfg.gains_path, "gain preset (its dt_s is the loop period)");
  app.add_option("--maneuver", a->cfg.maneuver_path, "maneuver");
  app.add_option("--wind", a->cfg.wind_path,
                 "the air the plant flies in: steady wind, Dryden turbulence, gusts (config/wind/*.yaml; default: "
                 "still air)");
  app.add_option("--rig", a->rig_path, "rig settings (DDS domain, partition, QoS, loop priority, CPUs)");
  app.add_option("--seed", a->seed, "sensor noise seed");
  app.add_option("--duration", a->duration_s, "stop after this many simulated seconds (0: the whole maneuver)");
}

// The rig's settings overridden: the loop's priority and CPU, DDS.
void DeclareRig(CLI::App& app, Args* a) {
  app.add_option("--priority", a->priority, "override the rig's SCHED_FIFO priority");
  app.add_option("--cpu", a->cpu, "override the rig's loop CPU (-1: not pinned)");
  app.add_option("--domain", a->domain, "override the rig's DDS domain");
  app.add_option("--partition", a->partition, "override the rig's DDS partition");
  app.add_option("--rig-name", a->rig_name, "override the rig's name (announced in DDS discovery; a lab's monitor shows it)");
  app.add_flag("--no-shm", a->no_shm, "UDPv4 only (no shared-memory transport)");
  xvert::rig::AddSecurityFlags(app, &a->no_security, &a->security_dir);
  app.add_option("--peer", a->peers, "unicast discovery peer (repeatable)");
}

// How the run goes: noise, real time, the responder, its outputs, the wait
// for its readers.
void DeclareRun(CLI::App& app, Args* a) {
  app.add_flag("--no-noise", a->no_noise, "noise-free sensors");
  app.add_flag("--no-realtime", a->no_realtime, "do not ask for SCHED_FIFO and mlockall (the report says so)");
  app.add_flag("--responder", a->responder, "answer frames with an in-process DDS flight controller");
  app.add_option("--truth-csv", a->truth_csv, "write the ground truth of every step to this CSV");
  app.add_option("--report-json", a->report_json, "write the final report as JSON here");
  app.add_flag("--quiet", a->quiet, "no progress lines");
  app.add_option("--wait-readers", a->wait_readers,
                 "wait (--wait-timeout at most) for this many frame readers before starting");
  app.add_option("--wait-timeout", a->wait_timeout_s,
                 "how long --wait-readers waits [s] (default 10; 60 with DDS Security: every match waits for an "
                 "authentication handshake, seconds on a loaded host)")
      ->check(CLI::PositiveNumber);
  app.add_option("--rejoin-after", a->rejoin_after_s,
                 "when fewer than --wait-readers frame readers have matched after this long [s], join the domain "
                 "again as a new participant, until --wait-timeout (default 15 with DDS Security, never without: a "
                 "pair that has not authenticated by then may never; 0: never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--lockstep-timeout-ms", a->lockstep_timeout_ms, "override the rig's lockstep timeout");
}

// Soak runs: the maneuver again and again, summaries, rotated ground truth.
void DeclareSoak(CLI::App& app, Args* a) {
  app.add_flag("--soak", a->soak,
               "fly the maneuver again and again, back to back, until --duration (or a signal), with tracking "
               "metrics per repetition");
  app.add_option("--summary-every-s", a->summary_every_s, "a soak summary line every S seconds (0: none)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--summary-jsonl", a->summary_jsonl, "the soak summaries (and repetitions) as JSON lines here");
  app.add_option("--truth-max-mb", a->truth_max_mb, "rotate the ground-truth CSV at this size [MiB] (0: never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--truth-keep", a->truth_keep, "rotated ground-truth CSVs kept")->check(CLI::Range(0, 1000));
  app.add_option("--linger-s", a->linger_s,
                 "after the loop, keep counting commands this long (default: 0.5 s with --soak, 0.3 s with DDS "
                 "Security, else 0)");
}

// The command path: how commands take effect, the modelled FC and link,
// the DDS threads' priority, the failsafe.
void DeclareCommandPath(CLI::App& app, Args* a) {
  app.add_option("--apply", a->apply_name,
                 "how a command takes effect: arrival (at its reception, inside the period) or next_frame "
                 "(overrides the rig's loop.command_apply)")
      ->check(CLI::IsMember({"arrival", "next_frame"}));
  app.add_option("--fc-compute", a->compute_spec,
                 "SIL, lockstep: the FC's own step time, ms: constant:D | uniform:LO:HI | normal:MEAN:SD | "
                 "empirical:FILE (a real MCU's, not an infinitely fast one's)");
  app.add_option("--virtual-delay", a->virtual_delay_spec,
                 "lockstep: the link's delay, same forms: each command reaches the plant at its frame time + a "
                 "draw (the batch replay's --delay, bit for bit)");
  app.add_option("--virtual-loss", a->virtual_loss, "lockstep: fraction of commands the virtual link loses")
      ->check(CLI::Range(0.0, 0.99));
  app.add_option("--delay-seed", a->delay_seed, "seed of the virtual link delay's draws (the batch replay's: 7)");
  app.add_option("--fc-compute-seed", a->compute_seed, "seed of the FC compute time's draws (the batch replay's: 11)");
  app.add_option("--dds-priority", a->dds_priority,
                 "SCHED_FIFO priority of the DDS threads, below the loop's (0: SCHED_OTHER; default: the rig's "
                 "loop.dds_priority)")
      ->check(CLI::Range(0, 99));
  app.add_option("--failsafe", a->failsafe_name,
                 "HITL, lockstep: what the plant gets once the command path is stale: hold | hover | motors_off | "
                 "stop (overrides the rig's loop.failsafe)")
      ->check(CLI::IsMember({"hold", "hover", "motors_off", "stop"}));
  app.add_option("--stale-after-periods", a->stale_after,
                 "periods in a row without a new command that make the command path stale (overrides the rig's "
                 "loop.stale_after_periods)")
      ->check(CLI::Range(1, 1000));
}

// The experiment and the rig, and the controller; false (said on stderr)
// when one does not load or the rig's rate is not the gain preset's.
bool Load(const Args& a, sim::LoadedExperiment* e, xvert::rig::RigParams* rig, ControllerKind* kind) {
  try {
    *e = sim::LoadExperiment(a.cfg);
    *rig = xvert::rig::LoadRig(a.rig_path);
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "xvert_rt_sim: %s\n", ex.what());
    return false;
  }
  if (!xvert::ctrl::ParseControllerKind(a.controller.c_str(), kind)) {
    std::fprintf(stderr, "xvert_rt_sim: --controller: unknown controller '%s' (BNC, NDI, INDI)\n", a.controller.c_str());
    return false;
  }
  const double loop_rate = 1.0 / sim::PeriodFromFloat(e->gains.dt_s);
  if (std::fabs(loop_rate - rig->rate_hz) > 1e-6 * rig->rate_hz) {
    std::fprintf(stderr, "xvert_rt_sim: %s: loop.rate_hz = %g does not match the gain preset '%s' (dt_s = %g s, %g Hz)\n",
                 a.rig_path.c_str(), rig->rate_hz, e->gains.name.c_str(), double(e->gains.dt_s), loop_rate);
    return false;
  }
  return true;
}

// How commands take effect and what the failsafe does; the modelled FC
// compute time and virtual link, refused (said on stderr) where the mode
// has its own.
bool CommandPath(const Args& a, const xvert::rig::RigParams& rig, node::RtLoop::Config* loop) {
  const std::string apply = a.apply_name.empty() ? rig.command_apply : a.apply_name;
  (void)sim::ParseApplyMode(apply, &loop->apply);  // both checked when read
  (void)node::ParseFailsafeAction(a.failsafe_name.empty() ? rig.failsafe : a.failsafe_name, &loop->failsafe);  // checked
  loop->stale_after_periods = a.stale_after > 0 ? a.stale_after : rig.stale_after_periods;
  std::string spec_error;
  if (!a.compute_spec.empty() && !sim::DelayModel::FromSpec(a.compute_spec, 0.0, &loop->fc_compute, &spec_error)) {
    std::fprintf(stderr, "xvert_rt_sim: --fc-compute: %s\n", spec_error.c_str());
    return false;
  }
  if ((!a.virtual_delay_spec.empty() || a.virtual_loss > 0.0) &&
      !sim::DelayModel::FromSpec(a.virtual_delay_spec.empty() ? "none" : a.virtual_delay_spec, a.virtual_loss,
                                 &loop->virtual_delay, &spec_error)) {
    std::fprintf(stderr, "xvert_rt_sim: --virtual-delay: %s\n", spec_error.c_str());
    return false;
  }
  if (loop->virtual_delay.enabled() && a.mode_name != "lockstep") {
    std::fprintf(stderr, "xvert_rt_sim: --virtual-delay and --virtual-loss are for --mode lockstep (in HITL the "
                         "link's own delay is felt)\n");
    return false;
  }
  if (loop->fc_compute.enabled() && a.mode_name == "hitl") {
    std::fprintf(stderr, "xvert_rt_sim: --fc-compute is for sil and lockstep (in HITL the FC's own time is felt)\n");
    return false;
  }
  loop->virtual_delay_seed = a.delay_seed;
  loop->fc_compute_seed = a.compute_seed;
  return true;
}

// The loop: the plant and its controller, the run's length and rhythm, the
// soak settings and the real-time request.
void Loop(const Args& a, const xvert::rig::RigParams& rig, const sim::LoadedExperiment& e, const sim::SilSetup& s,
          node::NodeOptions* o) {
  const double loop_rate = 1.0 / sim::PeriodFromFloat(e.gains.dt_s);
  o->loop.mode = a.mode_name == "sil" ? node::Mode::kSil : a.mode_name == "hitl" ? node::Mode::kHitl : node::Mode::kLockstep;
  o->loop.sim = {s.vehicle, s.sensors, s.maneuver, sim::PeriodFromFloat(e.gains.dt_s), a.seed, !a.no_noise, s.max_substep_s};
  o->loop.sim.wind = s.wind;
  o->loop.fc = s.fc;
  o->loop.run_id = std::random_device{}();
  o->loop.lockstep_timeout_ns =
      static_cast<std::int64_t>((a.lockstep_timeout_ms > 0.0 ? a.lockstep_timeout_ms : rig.lockstep_timeout_ms) * 1e6);
  o->wait_for_readers = a.wait_readers;
  o->loop.stats_period_steps = static_cast<std::int64_t>(std::lround(loop_rate));
  if (a.duration_s > 0.0) o->loop.max_steps = static_cast<std::int64_t>(std::lround(a.duration_s * loop_rate));
  o->loop.sim.repeat_maneuver = a.soak;
  if (a.summary_every_s > 0.0)
    o->loop.summary_period_steps = std::max<std::int64_t>(1, std::lround(a.summary_every_s * loop_rate));
  o->summary_jsonl_path = a.summary_jsonl;
  o->truth_max_bytes = static_cast<std::uint64_t>(a.truth_max_mb * 1024.0 * 1024.0);
  o->truth_keep = a.truth_keep;
  o->linger_s = a.linger_s >= 0.0 ? a.linger_s : (a.soak ? 0.5 : 0.0);
  o->realtime.priority = a.priority > 0 ? a.priority : rig.priority;
  o->realtime.cpu = a.cpu >= -1 ? a.cpu : rig.cpu;
  o->realtime.lock_memory = rig.lock_memory;
  if (a.no_realtime) {
    o->realtime.priority = 0;
    o->realtime.lock_memory = false;
  }
}

// The rig's DDS settings, each overridden by its flag when given; an
// explicit --partition, even an empty one, is taken as given (and refused
// when it is not a plain name: said on stderr).
bool Dds(const Args& a, const xvert::rig::RigParams& rig, node::NodeOptions* o) {
  const xvert::rig::DdsOverrides flags{
      .domain_id = a.domain, .partition = a.partition, .qos_file = {}, .no_shm = a.no_shm, .initial_peers = a.peers,
      .rig_name = a.rig_name, .no_security = a.no_security, .security_dir = a.security_dir,
      // With --responder its own participant also writes the commands: an
      // identity of its own, whose permissions say so (the simulator's do not).
      .security_role = a.responder ? "responder" : "simulator"};
  xvert::rig::ApplyRigDds(rig, flags, &o->dds);
  if (a.partition_given) o->dds.partition = a.partition;
  if (const std::string why = xvert::dds::PartitionError(o->dds.partition); !why.empty()) {
    std::fprintf(stderr, "xvert_rt_sim: %s: %s\n", a.partition_given ? "--partition" : a.rig_path.c_str(), why.c_str());
    return false;
  }
  o->dds.participant_name = std::string(xvert::dds::role::kSimulator);
  o->wait_timeout_s = a.wait_timeout_s > 0.0 ? a.wait_timeout_s : (o->dds.security.enabled ? 60.0 : 10.0);
  o->rejoin_after_s = a.rejoin_after_s >= 0.0 ? a.rejoin_after_s : (o->dds.security.enabled ? 15.0 : 0.0);
  // With DDS Security a reader a few frames behind lost the last of them
  // when rt_sim deleted its participant at once (up to 18 of 1000 here, on
  // a loaded host; none without security): stay 0.3 s.
  if (a.linger_s < 0.0 && !a.soak && o->dds.security.enabled) o->linger_s = 0.3;
  o->publisher_cpu = rig.dds_cpu;
  o->dds_priority = a.dds_priority >= 0 ? a.dds_priority : rig.dds_priority;
  return true;
}

// The whole NodeOptions; false (said on stderr) on a bad setting.
bool MakeNodeOptions(const Args& a, const xvert::rig::RigParams& rig, const sim::LoadedExperiment& e,
                     ControllerKind kind, node::NodeOptions* o) {
  if (!CommandPath(a, rig, &o->loop)) return false;
  const sim::SilSetup s = sim::MakeSilSetup(e, kind, a.seed);
  Loop(a, rig, e, s, o);
  if (!Dds(a, rig, o)) return false;
  o->responder = a.responder;
  o->responder_fc = s.fc;
  o->truth_csv_path = a.truth_csv;
  o->progress = !a.quiet;
  o->config_hash = e.config_hash;
  o->report_json_path = a.report_json;
  return true;
}

// The report on stdout (and as JSON), and the exit status.
int Report(const node::NodeOptions& o, const node::NodeResult& r) {
  if (!r.grant.realtime()) std::fprintf(stderr, "xvert_rt_sim: not real-time: %s\n", r.grant.note.c_str());
  std::fputs(node::FormatReport(o, r).c_str(), stdout);
  if (!o.report_json_path.empty()) {
    std::ofstream out(o.report_json_path);
    out << node::ReportJson(o, r);
    if (!out) {
      std::fprintf(stderr, "xvert_rt_sim: %s: cannot write the report\n", o.report_json_path.c_str());
      return 2;
    }
  }
  if (r.lost_rows()) {
    std::fprintf(stderr, "xvert_rt_sim: rows were lost (ground truth: %llu dropped, %llu failed writes; "
                 "summaries: %llu lines)\n", static_cast<unsigned long long>(r.stats.states_dropped),
                 static_cast<unsigned long long>(r.truth_rows_lost),
                 static_cast<unsigned long long>(r.summary_lines_lost));
    return 4;
  }
  if (r.stats.stopped_by_failsafe) {
    std::fprintf(stderr, "xvert_rt_sim: the failsafe stopped the run (the command path went stale)\n");
    return 3;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Real-time X-Vert simulator node (SCHED_FIFO loop, Fast DDS)"};
  Args a(XVERT_SOURCE_DIR);
  DeclareExperiment(app, &a);
  DeclareRig(app, &a);
  DeclareRun(app, &a);
  DeclareSoak(app, &a);
  DeclareCommandPath(app, &a);
  CLI11_PARSE(app, argc, argv);
  a.partition_given = app.count("--partition") > 0;

  sim::LoadedExperiment e;
  xvert::rig::RigParams rig;
  ControllerKind kind;
  if (!Load(a, &e, &rig, &kind)) return 2;
  node::NodeOptions o;
  if (!MakeNodeOptions(a, rig, e, kind, &o)) return 2;

  const std::atomic<bool>& stop = xvert::rt::InstallStopSignalHandlers();

  if (!a.quiet) {
    std::fprintf(stderr, "[rt_sim] mode %s, %s, %.0f Hz, domain %d partition '%s'%s, run id %u\n", a.mode_name.c_str(),
                 a.controller.c_str(), 1.0 / sim::PeriodFromFloat(e.gains.dt_s), o.dds.domain_id,
                 o.dds.partition.c_str(), o.dds.shared_memory ? "" : " (UDP only)", o.loop.run_id);
  }
  const node::NodeResult r = node::RunNode(o, &stop);
  if (!r.ok) {
    std::fprintf(stderr, "xvert_rt_sim: %s\n", r.error.c_str());
    return 2;
  }
  return Report(o, r);
}
