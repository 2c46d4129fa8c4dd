// A log file with bounded disk use, for soak runs: it rotates by size and/or
// age. On rotation path.{keep-1} -> path.{keep}, ..., path -> path.1 (the
// oldest, path.{keep}, is overwritten), and a new path starts with the same
// preamble (e.g. a '#' metadata line and a CSV header), so that every file is
// readable on its own. keep = 0 keeps no rotated file (path starts afresh).
//
// Nothing is lost without a count. Each record goes to the kernel in one
// write(2) when Write() is called (no user-space buffer: a crash of the
// process loses nothing written), and a write that fails or falls short (a
// full disk) is undone to the record's start, so that a file never ends in
// a torn record: the record is counted lost, with the reason. The counts
// tell what is where: records written, records lost, and records on disk
// (written, less those in files rotation deleted), which a reader can
// check by counting the rows of path, path.1 ... path.keep.
//
// Threads: one writer. Not real-time safe (system calls, rename): for a
// logger thread fed through a queue.
#pragma once

#include <cstdint>
#include <string>

namespace xvert::rt {

class RotatingFile {
 public:
  struct Options {
    std::string path;
    std::uint64_t max_bytes = 0;     // rotate before a write that would pass this (0: no size limit)
    double max_age_s = 0.0;          // rotate once the current file is this old (0: no age limit)
    int keep = 4;                    // rotated files kept: path.1 (newest) .. path.keep
    std::string preamble;            // written at the start of every file
  };

  RotatingFile() = default;
  RotatingFile(const RotatingFile&) = delete;
  RotatingFile& operator=(const RotatingFile&) = delete;
  ~RotatingFile() { Close(); }

  // Creates (truncates) path and writes the preamble; the counters start
  // at zero. False, with a one-line reason, when it cannot.
  bool Open(const Options& o, std::string* error);
  bool is_open() const { return fd_ >= 0; }

  // Appends one record of n bytes (a record never straddles two files),
  // rotating first when a limit says so. False when the record was lost
  // (the write failed or fell short, and was undone).
  bool Write(const char* data, std::size_t n);

  void Flush() {}  // every record is with the kernel already
  void Close();

  std::uint64_t rotations() const { return rotations_; }
  std::uint64_t bytes_total() const { return bytes_total_; }  // all files, preambles excluded
  std::uint64_t records_written() const { return records_written_; }
  std::uint64_t records_lost() const { return records_lost_; }  // failed or short writes, undone
  // Written records still in path, path.1 ... path.keep.
  std::uint64_t records_on_disk() const;
  std::uint64_t write_errors() const { return records_lost_; }
  const std::string& last_error() const { return last_error_; }

  // path.i (i >= 1), or path itself for i = 0.
  static std::string RotatedName(const std::string& path, int i);

 private:
  bool Rotate();
  bool StartFile();
  // One write(2) of the whole record, undone on failure. False: lost.
  bool WriteAll(const char* data, std::size_t n);

  Options o_;
  int fd_ = -1;
  std::uint64_t bytes_ = 0;  // in the current file, preamble included
  std::int64_t opened_ns_ = 0;
  std::uint64_t rotations_ = 0;
  std::uint64_t bytes_total_ = 0;
  std::uint64_t records_written_ = 0;
  std::uint64_t records_lost_ = 0;
  // Records in path.i for i = 0 .. keep (index 0: the current file).
  static constexpr int kMaxTracked = 64;
  std::uint64_t records_in_file_[kMaxTracked + 1] = {};
  std::string last_error_;
};

}  // namespace xvert::rt
