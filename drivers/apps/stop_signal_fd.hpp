// SIGINT and SIGTERM as a readable fd for the link tools' ppoll loops (no
// global handler state): both blocked in the calling thread (start-up, before
// any other thread) and delivered to a non-blocking signalfd. Their
// dispositions are reset to default first: a shell starts background jobs
// with SIGINT ignored, and an ignored signal never reaches a signalfd, so
// `kill -INT` from a script would otherwise do nothing.
#pragma once

namespace xvert::udp_tools {

// The signalfd, or -1 (errno set) when it cannot be made.
int StopSignalFd();

}  // namespace xvert::udp_tools
