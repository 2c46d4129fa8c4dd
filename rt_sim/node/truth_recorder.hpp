// The truth recorder: the ground truth of every step, as the publisher
// thread takes it from the loop, into a CSV (NodeOptions::truth_csv_path,
// rotated at truth_max_bytes, truth_keep files kept; the columns are
// kTruthHeader's) and, for tests, into memory (keep_truth). A row that does
// not reach the file whole is undone and counted lost, and said once, live,
// on stderr; the report and the exit status say the rest.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "node.hpp"
#include "xvert/rt/rotating_file.hpp"

namespace xvert::sim::node {

class TruthRecorder {
 public:
  // Opens the CSV when a path is given; reserves `reserve_rows` for the
  // copy in memory (allocated here, not while the loop runs). False with
  // *error set when the CSV cannot be opened.
  bool Open(const NodeOptions& o, std::size_t reserve_rows, std::string* error);
  void Record(const StatePod& s);  // publisher thread
  // Closes the CSV; its counts, and the rows kept in memory, into *r.
  void Finish(NodeResult* r);

 private:
  bool csv_ = false;
  bool keep_ = false;
  rt::RotatingFile file_;
  std::vector<StatePod> rows_;
};

}  // namespace xvert::sim::node
