// RunNode: the node's parts (node.hpp) composed, in the order they must
// start and stop.
#include "node.hpp"

#include <chrono>
#include <memory>
#include <thread>

#include "command_intake.hpp"
#include "loop_thread.hpp"
#include "node_dds.hpp"
#include "publisher.hpp"
#include "responder.hpp"
#include "soak_summary.hpp"
#include "thread_placement.hpp"
#include "tracking_recorder.hpp"
#include "truth_recorder.hpp"
#include "xvert/rt/stop_signal.hpp"

namespace xvert::sim::node {

namespace {

// The run's end, once the loop thread has returned: the DDS threads stop,
// the publisher after it has drained every queue.
void EndRun(RtLoop& loop, const NodeOptions& o, CommandIntake& intake, std::thread& intake_thread,
            Publisher& publisher, std::atomic<bool>& done, NodeDds& dds, NodeResult* res) {
  // The final statistics go out too (this thread is now the queue's only
  // producer: the loop thread has ended).
  res->stats = loop.Snapshot();
  (void)loop.stats_out().Push(res->stats);
  publisher.Wake();  // out now, not after the linger
  // Commands still on their way answer frames of this run: count them.
  if (o.linger_s > 0.0)
    std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<std::int64_t>(o.linger_s * 1e3)));
  intake.Stop();
  intake_thread.join();
  // The last, partial summary window, once every command is counted.
  if (o.loop.summary_period_steps > 0) {
    LoopStatsPod last = loop.CloseSummaryWindow();
    last.final_window = true;
    (void)loop.stats_out().Push(last);
  }
  done.store(true, std::memory_order_release);
  publisher.Wake();
  dds.commands().Wake();
  if (dds.responder_frames()) dds.responder_frames()->Wake();
}

}  // namespace

NodeResult RunNode(const NodeOptions& o, const std::atomic<bool>* stop) {
  NodeResult res;
  res.metadata = rt::CollectRunMetadata();
  // The loop owns its queues (a few hundred kB): on the heap, before the
  // real-time thread starts.
  auto loop = std::make_unique<RtLoop>(o.loop);
  if (loop->error()) {
    res.error = std::string("flight controller parameter '") + loop->error() + "' is invalid";
    return res;
  }
  const CallerMask caller_mask;  // this thread moves to the DDS CPU (thread_placement.hpp)
  rt::PinCurrentThread(o.publisher_cpu);
  NodeDds dds;
  Responder responder;
  if (!dds.Open(o, &responder, &res.error)) return res;
  const bool peers = dds.WaitForPeers(o, &responder, &res.error);
  res.dds_rejoins = dds.rejoins();
  res.dds_priority_granted = dds.fifo_granted();
  if (!peers) return res;
  TruthRecorder truth;
  const bool reserve_truth = o.keep_truth && !loop->simulator().repeats();
  if (!truth.Open(o, reserve_truth ? static_cast<size_t>(loop->total_steps()) : 0, &res.error)) return res;
  SoakSummary summary;
  if (!summary.Open(o, &res.error)) return res;
  TrackingRecorder tracking(*loop, o);
  CommandIntake intake(*loop, dds, o);
  Publisher publisher(*loop, dds, o, intake, truth, tracking, summary);

  std::atomic<bool> done{false};
  std::thread publisher_thread = StartDdsThread(o, [&] { publisher.Run(done); });
  std::thread intake_thread = StartDdsThread(o, [&] { intake.Run(); });
  std::thread responder_thread;
  if (o.responder)
    responder_thread =
        StartDdsThread(o, [&] { responder.Run(*dds.responder_frames(), *dds.responder_commands(), done); });
  // The real-time loop, with the CPUs kept out of deep idle states for the
  // run (cyclictest's default too).
  const rt::CpuLatencyRequest pm_qos(o.realtime.priority > 0 ? o.cpu_dma_latency_us : -1);
  res.cpu_dma_latency_us = pm_qos.active() ? pm_qos.latency_us() : -1;
  std::thread rt_thread([&] { RunLoopThread(*loop, o, caller_mask.mask(), stop, &res.grant); });
  rt_thread.join();
  res.interrupted = stop && stop->load() && loop->steps() < loop->total_steps();

  EndRun(*loop, o, intake, intake_thread, publisher, done, dds, &res);
  publisher_thread.join();
  if (responder_thread.joinable()) responder_thread.join();
  truth.Finish(&res);
  summary.Finish(&res);
  intake.Finish(&res);
  res.wakeup_hist = loop->wakeup_total();
  tracking.Finish(&res);
  publisher.Finish(&res);
  res.responder_commands = responder.commands();
  res.ok = true;
  return res;
}

}  // namespace xvert::sim::node
