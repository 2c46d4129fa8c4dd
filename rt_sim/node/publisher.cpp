#include "publisher.hpp"

#include "dds_bridge.hpp"

namespace xvert::sim::node {

Publisher::Publisher(RtLoop& loop, NodeDds& dds, const NodeOptions& o, const CommandIntake& intake,
                     TruthRecorder& truth, TrackingRecorder& tracking, SoakSummary& soak)
    : loop_(loop),
      dds_(dds),
      o_(o),
      intake_(intake),
      truth_(truth),
      tracking_(tracking),
      soak_(soak),
      summaries_(o.loop.summary_period_steps > 0) {}

void Publisher::Run(const std::atomic<bool>& done) {
  rt::HandOffSignal& signal = loop_.publish_signal();
  std::uint32_t seen = signal.Seen();
  tracking_.Prefault();
  soak_.Start();
  for (;;) {
    const bool finishing = done.load(std::memory_order_acquire);
    const bool frames = DrainFrames();
    const bool states = DrainStates();
    const bool stats = DrainStats(finishing);
    const bool any = frames || states || stats;
    if (finishing && !any) break;
    if (!any) {
      signal.WaitFor(seen);
      seen = signal.Seen();
    }
  }
}

void Publisher::Wake() { loop_.publish_signal().Notify(); }

bool Publisher::DrainFrames() {
  bool any = false;
  FramePod f;
  while (loop_.frames_out().Pop(&f)) {
    any = true;
    if (dds_.frames().Write(ToMsg(f))) ++frames_published_;
  }
  return any;
}

bool Publisher::DrainStates() {
  bool any = false;
  StatePod s;
  while (loop_.states_out().Pop(&s)) {
    any = true;
    if (dds_.states().Write(ToMsg(s))) ++states_published_;
    truth_.Record(s);
    TrackingRecorder::RepetitionEnd end;
    if (tracking_.Add(s, &end) && summaries_) soak_.WriteRepetition(end.index, end.valid, end.metrics, end.touched);
  }
  return any;
}

bool Publisher::DrainStats(bool finishing) {
  bool any = false;
  LoopStatsPod st;
  while (loop_.stats_out().Pop(&st)) {
    any = true;
    dds_.stats().Write(ToMsg(st));
    faults_.Say(st, o_);
    if (o_.progress && !finishing && !summaries_) PrintProgress(st, loop_.total_steps());
    if (st.summary) {
      soak_.Write(st, st.final_window, frames_published_, intake_.taken(), tracking_.repetitions());
      ++summaries_written_;
    }
  }
  return any;
}

void Publisher::Finish(NodeResult* r) const {
  r->frames_published = frames_published_;
  r->states_published = states_published_;
  r->summaries = summaries_written_;
}

}  // namespace xvert::sim::node
