#include "loop_thread.hpp"

#include <cstdio>

#include "xvert/rt/stop_signal.hpp"

namespace xvert::emulator {

volatile std::sig_atomic_t g_stop = 0;

namespace {
extern "C" void OnSignal(int) { g_stop = 1; }
}  // namespace

void InstallStopHandlers() {
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
}

rt::RealtimeGrant PlaceLoopThread(int fifo, int cpu, std::string* note) {
  rt::RealtimeGrant grant;
  if (fifo > 0) {
    rt::RealtimeRequest req;
    req.priority = fifo;
    req.cpu = cpu;
    grant = rt::EnterRealtime(req);
    *note = grant.note;
  } else if (cpu >= 0) {
    if (rt::PinCurrentThread(cpu)) {
      grant.pinned = true;
      grant.cpu = cpu;
    } else {
      *note = "pinning to CPU " + std::to_string(cpu) + " refused";
    }
  }
  if (!note->empty()) std::fprintf(stderr, "xvert_fc_emulator: %s\n", note->c_str());
  return grant;
}

}  // namespace xvert::emulator
