// Fast DDS logs to stdout by default; stdout is for the programs' reports
// and summaries. Sends every Fast DDS log entry, Info and up, to stderr
// instead. Call before the first participant is created.
#pragma once

namespace xvert::hil::observer {

void FastDdsLogToStderr();

}  // namespace xvert::hil::observer
