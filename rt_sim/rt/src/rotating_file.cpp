#include "xvert/rt/rotating_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "xvert/rt/clock.hpp"

namespace xvert::rt {

std::string RotatingFile::RotatedName(const std::string& path, int i) {
  return i == 0 ? path : path + "." + std::to_string(i);
}

bool RotatingFile::Open(const Options& o, std::string* error) {
  Close();
  o_ = o;
  rotations_ = bytes_total_ = records_written_ = records_lost_ = 0;
  std::fill(std::begin(records_in_file_), std::end(records_in_file_), 0);
  if (o_.keep < 0) o_.keep = 0;
  o_.keep = std::min(o_.keep, kMaxTracked);
  if (!StartFile()) {
    Close();
    if (error) *error = last_error_;
    return false;
  }
  return true;
}

bool RotatingFile::WriteAll(const char* data, std::size_t n) {
  std::size_t done = 0;
  while (done < n) {
    const ssize_t w = ::write(fd_, data + done, n - done);
    if (w > 0) {
      done += static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    last_error_ = o_.path + ": write failed (" + (w < 0 ? std::strerror(errno) : "no progress") + ")";
    // Undo the part that went out: the file ends at a record boundary.
    if (done > 0 && ::ftruncate(fd_, static_cast<off_t>(bytes_)) == 0)
      (void)::lseek(fd_, static_cast<off_t>(bytes_), SEEK_SET);
    return false;
  }
  return true;
}

bool RotatingFile::StartFile() {
  fd_ = ::open(o_.path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    last_error_ = o_.path + ": cannot open for writing (" + std::strerror(errno) + ")";
    return false;
  }
  bytes_ = 0;
  records_in_file_[0] = 0;
  opened_ns_ = MonotonicNs();
  if (!o_.preamble.empty()) {
    if (!WriteAll(o_.preamble.data(), o_.preamble.size())) return false;  // the file stays open, empty
    bytes_ = o_.preamble.size();
  }
  return true;
}

bool RotatingFile::Rotate() {
  Close();
  if (o_.keep == 0) {
    std::remove(o_.path.c_str());
  } else {
    // rename() replaces the target: the oldest file goes first.
    for (int i = o_.keep - 1; i >= 0; --i) {
      const std::string from = RotatedName(o_.path, i);
      std::rename(from.c_str(), RotatedName(o_.path, i + 1).c_str());  // a missing one is fine
    }
  }
  for (int i = o_.keep; i >= 1; --i) records_in_file_[i] = records_in_file_[i - 1];
  records_in_file_[0] = 0;
  ++rotations_;
  return StartFile();
}

bool RotatingFile::Write(const char* data, std::size_t n) {
  const bool too_big = o_.max_bytes > 0 && bytes_ + n > o_.max_bytes && bytes_ > o_.preamble.size();
  const bool too_old = fd_ >= 0 && o_.max_age_s > 0.0 && double(MonotonicNs() - opened_ns_) * 1e-9 >= o_.max_age_s;
  // A file whose preamble could not be written (a full disk at rotation)
  // gets it before its first record, or that record is not written.
  const auto preamble = [&] {
    if (bytes_ > 0 || o_.preamble.empty()) return true;
    if (!WriteAll(o_.preamble.data(), o_.preamble.size())) return false;
    bytes_ = o_.preamble.size();
    return true;
  };
  if (fd_ < 0 || ((too_big || too_old) && !Rotate()) || !preamble() || !WriteAll(data, n)) {
    ++records_lost_;
    return false;
  }
  bytes_ += n;
  bytes_total_ += n;
  ++records_written_;
  ++records_in_file_[0];
  return true;
}

std::uint64_t RotatingFile::records_on_disk() const {
  std::uint64_t n = 0;
  for (int i = 0; i <= o_.keep; ++i) n += records_in_file_[i];
  return n;
}

void RotatingFile::Close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

}  // namespace xvert::rt
