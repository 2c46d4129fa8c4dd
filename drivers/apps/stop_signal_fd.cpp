#include "stop_signal_fd.hpp"

#include <pthread.h>
#include <signal.h>
#include <sys/signalfd.h>

namespace xvert::udp_tools {

int StopSignalFd() {
  signal(SIGINT, SIG_DFL);
  signal(SIGTERM, SIG_DFL);
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  return signalfd(-1, &set, SFD_NONBLOCK | SFD_CLOEXEC);
}

}  // namespace xvert::udp_tools
