#include "xvert/link/impairment.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace xvert::link {
namespace {

constexpr std::uint64_t kGolden = 0x9E3779B97F4A7C15ull;

// SplitMix64's output function (Steele, Lea and Flood, "Fast splittable
// pseudorandom number generators", OOPSLA 2014).
constexpr std::uint64_t SplitMix64Mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t state) : state_(state) {}
  std::uint64_t Next() {
    state_ += kGolden;
    return SplitMix64Mix(state_);
  }
  // Uniform in [0, 1) with 53 random bits.
  double NextUnit() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

 private:
  std::uint64_t state_;
};

constexpr double kPi = 3.14159265358979323846;

std::int64_t MsToNs(double ms) { return static_cast<std::int64_t>(std::llround(ms * 1e6)); }

double ClampProbability(double p) {
  if (!(p >= 0.0)) return 0.0;  // NaN too
  return p > 1.0 ? 1.0 : p;
}

double ClampDelayMs(double ms) {
  if (!(ms >= 0.0)) return 0.0;
  return ms > ImpairmentConfig::kMaxDelayMs ? ImpairmentConfig::kMaxDelayMs : ms;
}

bool CheckRange(const char* name, double value, double lo, double hi, std::string* error) {
  if (std::isfinite(value) && value >= lo && value <= hi) return true;
  if (error != nullptr) {
    *error = std::string("impairment: ") + name + " = " + std::to_string(value) + " out of range [" +
             std::to_string(lo) + ", " + std::to_string(hi) + "]";
  }
  return false;
}

}  // namespace

bool ImpairmentConfig::Validate(std::string* error) const {
  return CheckRange("delay_ms", delay_ms, 0.0, kMaxDelayMs, error) &&
         CheckRange("jitter_ms", jitter_ms, 0.0, kMaxDelayMs, error) &&
         CheckRange("loss", loss, 0.0, 1.0, error) && CheckRange("duplicate", duplicate, 0.0, 1.0, error) &&
         CheckRange("reorder", reorder, 0.0, 1.0, error);
}

const char* ToString(ImpairmentConfig::Jitter kind) {
  switch (kind) {
    case ImpairmentConfig::Jitter::kNone:
      return "none";
    case ImpairmentConfig::Jitter::kUniform:
      return "uniform";
    case ImpairmentConfig::Jitter::kNormal:
      return "normal";
  }
  return "?";
}

bool ParseJitter(const std::string& text, ImpairmentConfig::Jitter* kind) {
  if (text == "none") {
    *kind = ImpairmentConfig::Jitter::kNone;
  } else if (text == "uniform") {
    *kind = ImpairmentConfig::Jitter::kUniform;
  } else if (text == "normal") {
    *kind = ImpairmentConfig::Jitter::kNormal;
  } else {
    return false;
  }
  return true;
}

PacketFate FateOf(const ImpairmentConfig& config, std::uint64_t packet_index) {
  SplitMix64 rng(SplitMix64Mix(config.seed) ^ packet_index);
  // All five draws, always, in this order (see the header).
  const double u_loss = rng.NextUnit();
  const double u_duplicate = rng.NextUnit();
  const double u_reorder = rng.NextUnit();
  const double u_jitter_a = rng.NextUnit();
  const double u_jitter_b = rng.NextUnit();

  PacketFate fate;
  fate.lost = u_loss < config.loss;
  fate.duplicated = !fate.lost && u_duplicate < config.duplicate;
  fate.reordered = !fate.lost && u_reorder < config.reorder;
  double jitter_ms = 0.0;
  switch (config.jitter_kind) {
    case ImpairmentConfig::Jitter::kNone:
      break;
    case ImpairmentConfig::Jitter::kUniform:
      jitter_ms = u_jitter_a * config.jitter_ms;
      break;
    case ImpairmentConfig::Jitter::kNormal: {
      // Box-Muller; 1 - u is in (0, 1], so the log is finite.
      const double z = std::sqrt(-2.0 * std::log(1.0 - u_jitter_a)) * std::cos(2.0 * kPi * u_jitter_b);
      jitter_ms = std::fabs(z) * config.jitter_ms;
      break;
    }
  }
  fate.delay_ns = MsToNs(config.delay_ms) + MsToNs(jitter_ms);
  return fate;
}

Impairment::Impairment(const ImpairmentConfig& config) : config_(config), slots_(kCapacity) {
  config_.delay_ms = ClampDelayMs(config_.delay_ms);
  config_.jitter_ms = ClampDelayMs(config_.jitter_ms);
  config_.loss = ClampProbability(config_.loss);
  config_.duplicate = ClampProbability(config_.duplicate);
  config_.reorder = ClampProbability(config_.reorder);
}

bool Impairment::Push(const std::uint8_t* data, std::size_t len, std::int64_t release_ns, std::uint8_t copies) {
  if (count_ == kCapacity) {
    ++counters_.overflow;
    return false;
  }
  Slot& s = slots_[(head_ + count_) % kCapacity];
  s.release_ns = std::max(release_ns, tail_release_ns_);
  s.len = static_cast<std::uint16_t>(len);
  s.copies = copies;
  if (len > 0) std::memcpy(s.data, data, len);
  tail_release_ns_ = s.release_ns;
  ++count_;
  return true;
}

void Impairment::FlushHeld(bool timed_out) {
  has_held_ = false;
  std::int64_t release = held_due_ns_;
  if (timed_out) release = std::max(release, held_offer_ns_ + kReorderTimeoutNs);
  Push(held_.data, held_.len, release, held_.copies);
}

void Impairment::Offer(const std::uint8_t* data, std::size_t len, std::int64_t now_ns) {
  const std::uint64_t index = next_index_++;
  ++counters_.offered;
  if (len > kMaxPacketBytes) {
    ++counters_.oversized;
    return;
  }
  if (has_held_ && now_ns >= held_offer_ns_ + kReorderTimeoutNs) FlushHeld(true);

  const PacketFate fate = FateOf(config_, index);
  if (fate.lost) {
    ++counters_.dropped;
    return;
  }
  const std::uint8_t copies = fate.duplicated ? 2 : 1;
  const std::int64_t due = now_ns + fate.delay_ns;

  if (fate.reordered && !has_held_) {
    has_held_ = true;
    held_.len = static_cast<std::uint16_t>(len);
    held_.copies = copies;
    if (len > 0) std::memcpy(held_.data, data, len);
    held_offer_ns_ = now_ns;
    held_due_ns_ = due;
    ++counters_.reordered;
  } else {
    if (!Push(data, len, due, copies)) return;  // overflow: a held packet keeps waiting
    if (has_held_) FlushHeld(false);
  }
  if (fate.duplicated) ++counters_.duplicated;
  if (fate.delay_ns > 0) ++counters_.delayed;
}

bool Impairment::Release(std::int64_t now_ns, std::uint8_t* buf, std::size_t cap, std::size_t* len,
                         std::int64_t* release_ns) {
  if (has_held_ && now_ns >= held_offer_ns_ + kReorderTimeoutNs) FlushHeld(true);
  while (count_ > 0) {
    Slot& s = slots_[head_];
    if (s.release_ns > now_ns) return false;
    if (s.len > cap) {
      // The caller's buffer cannot take it: discard every copy, say so.
      ++counters_.oversized;
      head_ = (head_ + 1) % kCapacity;
      --count_;
      continue;
    }
    if (s.len > 0) std::memcpy(buf, s.data, s.len);
    *len = s.len;
    if (release_ns != nullptr) *release_ns = s.release_ns;
    ++counters_.released;
    if (--s.copies == 0) {
      head_ = (head_ + 1) % kCapacity;
      --count_;
    }
    return true;
  }
  return false;
}

std::int64_t Impairment::NextReleaseNs() const {
  std::int64_t next = std::numeric_limits<std::int64_t>::max();
  if (count_ > 0) next = slots_[head_].release_ns;
  if (has_held_) next = std::min(next, held_offer_ns_ + kReorderTimeoutNs);
  return next;
}

}  // namespace xvert::link
