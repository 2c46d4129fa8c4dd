// Tests of the COBS framing (drivers/include/xvert/link/cobs.hpp) that
// carries FC-link messages over the processor-in-the-loop bench's UART:
// known encodings from the COBS paper's rules, round trips of random
// messages, the frame collector over a byte stream, and damaged frames
// refused by the framing or, where the damage keeps the structure valid, by
// the FC-link CRC.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "xvert/link/cobs.hpp"
#include "xvert/link/protocol.hpp"

namespace xvert::link {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes Encode(const Bytes& m) {
  Bytes out(CobsMaxEncodedSize(m.size()));
  const std::size_t n = CobsEncode(m.data(), m.size(), out.data(), out.size());
  out.resize(n);
  return out;
}

// -1 as the only element: refused.
std::vector<int> Decode(const Bytes& f, std::size_t cap = 4096) {
  Bytes out(cap);
  const long n = CobsDecode(f.data(), f.size(), out.data(), out.size());
  if (n < 0) return {-1};
  return std::vector<int>(out.begin(), out.begin() + n);
}

std::vector<int> Ints(const Bytes& b) { return std::vector<int>(b.begin(), b.end()); }

TEST(Cobs, KnownEncodings) {
  EXPECT_EQ(Encode({}), (Bytes{0x01}));
  EXPECT_EQ(Encode({0x00}), (Bytes{0x01, 0x01}));
  EXPECT_EQ(Encode({0x00, 0x00}), (Bytes{0x01, 0x01, 0x01}));
  EXPECT_EQ(Encode({0x11, 0x22, 0x00, 0x33}), (Bytes{0x03, 0x11, 0x22, 0x02, 0x33}));
  EXPECT_EQ(Encode({0x11, 0x00, 0x00, 0x00}), (Bytes{0x02, 0x11, 0x01, 0x01, 0x01}));
  // 254 non-zero bytes fill one block (code 0xFF, no implied zero).
  Bytes run(254);
  for (std::size_t i = 0; i < run.size(); ++i) run[i] = static_cast<std::uint8_t>(1 + i % 255);
  const Bytes e = Encode(run);
  ASSERT_EQ(e.size(), 256u);
  EXPECT_EQ(e.front(), 0xFF);
  EXPECT_EQ(e.back(), 0x01);
  EXPECT_EQ(Decode(e), Ints(run));
}

TEST(Cobs, EncodedBytesHaveNoZeroAndFitTheBound) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 2000; ++trial) {
    Bytes m(rng() % 700);
    for (auto& b : m) b = static_cast<std::uint8_t>(rng() % 4 == 0 ? 0 : rng());
    const Bytes e = Encode(m);
    ASSERT_LE(e.size(), CobsMaxEncodedSize(m.size()));
    for (std::uint8_t b : e) ASSERT_NE(b, 0);
    ASSERT_EQ(Decode(e), Ints(m)) << "trial " << trial;
  }
}

TEST(Cobs, EncodeRefusesATooSmallBuffer) {
  const Bytes m(100, 0x42);
  Bytes out(CobsMaxEncodedSize(m.size()) - 1);
  EXPECT_EQ(CobsEncode(m.data(), m.size(), out.data(), out.size()), 0u);
}

TEST(Cobs, DecodeRefusesMalformedFrames) {
  EXPECT_EQ(Decode({}), std::vector<int>{-1});                        // empty frame
  EXPECT_EQ(Decode({0x03, 0x11, 0x00, 0x22}), std::vector<int>{-1});  // a zero inside
  EXPECT_EQ(Decode({0x00}), std::vector<int>{-1});                    // code 0
  EXPECT_EQ(Decode({0x05, 0x11, 0x22}), std::vector<int>{-1});        // code past the end
  EXPECT_EQ(Decode({0x03, 0x11, 0x22}, 1), std::vector<int>{-1});     // does not fit
}

TEST(Cobs, CollectorSplitsAStreamIntoFrames) {
  std::mt19937 rng(11);
  std::vector<Bytes> messages;
  Bytes stream = {0x00, 0x00};  // leading delimiters: no frame
  for (int i = 0; i < 200; ++i) {
    Bytes m(1 + rng() % kMaxMessageSize);
    for (auto& b : m) b = static_cast<std::uint8_t>(rng() % 3 == 0 ? 0 : rng());
    messages.push_back(m);
    const Bytes e = Encode(m);
    stream.insert(stream.end(), e.begin(), e.end());
    stream.push_back(kCobsDelimiter);
    if (i % 7 == 0) stream.push_back(kCobsDelimiter);  // back-to-back delimiters
  }
  CobsFrameCollector<CobsMaxEncodedSize(kMaxMessageSize)> c;
  std::size_t got = 0;
  for (std::uint8_t b : stream) {
    if (!c.Push(b)) continue;
    ASSERT_LT(got, messages.size());
    EXPECT_EQ(Decode(Bytes(c.frame(), c.frame() + c.size())), Ints(messages[got]));
    ++got;
  }
  EXPECT_EQ(got, messages.size());
  EXPECT_EQ(c.overruns(), 0u);
}

TEST(Cobs, CollectorDropsAnOverlongFrameAndResynchronises) {
  CobsFrameCollector<8> c;
  for (int i = 0; i < 20; ++i) EXPECT_FALSE(c.Push(0x55));
  EXPECT_FALSE(c.Push(kCobsDelimiter));  // the overlong frame is not reported
  EXPECT_EQ(c.overruns(), 1u);
  const Bytes e = Encode({0x01, 0x00, 0x02});
  for (std::uint8_t b : e) EXPECT_FALSE(c.Push(b));
  ASSERT_TRUE(c.Push(kCobsDelimiter));
  EXPECT_EQ(Decode(Bytes(c.frame(), c.frame() + c.size())), (std::vector<int>{1, 0, 2}));
}

// Every single-bit error and every byte replaced by a random value in a
// framed downlink: the framing refuses the frame, or the downlink decoder
// does (the CRC-32); none passes as a valid, different downlink.
TEST(Cobs, DamagedDownlinkFramesAreRefused) {
  Downlink d;
  d.run_id = 3;
  d.seq = 0x00010000u;  // zero bytes in the message, so COBS codes matter
  d.send_time_ns = 1'000'000'000ull;
  d.acc_mps2[2] = -9.81f;
  d.sonar_m = 0.0f;
  Bytes m(kDownlinkSize);
  ASSERT_EQ(EncodeDownlink(d, m.data(), m.size()), kDownlinkSize);
  const Bytes good = Encode(m);
  std::mt19937 rng(5);
  int by_framing = 0, by_decoder = 0;
  const auto check = [&](const Bytes& f) {
    Bytes out(kMaxMessageSize + 1);
    const long n = CobsDecode(f.data(), f.size(), out.data(), out.size());
    if (n < 0) {
      ++by_framing;
      return;
    }
    Downlink x;
    ASSERT_NE(DecodeDownlink(out.data(), static_cast<std::size_t>(n), &x), DecodeError::kOk);
    ++by_decoder;
  };
  for (std::size_t i = 0; i < good.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      Bytes f = good;
      f[i] = static_cast<std::uint8_t>(f[i] ^ (1u << bit));
      check(f);
    }
    for (int k = 0; k < 8; ++k) {
      Bytes f = good;
      std::uint8_t v = good[i];
      while (v == good[i]) v = static_cast<std::uint8_t>(rng());
      f[i] = v;
      check(f);
    }
  }
  // A frame cut short (a lost tail) or with a byte lost.
  for (std::size_t cut = 1; cut < good.size(); ++cut) check(Bytes(good.begin(), good.begin() + cut));
  for (std::size_t i = 0; i < good.size(); ++i) {
    Bytes f = good;
    f.erase(f.begin() + static_cast<std::ptrdiff_t>(i));
    check(f);
  }
  EXPECT_GT(by_framing, 0);
  EXPECT_GT(by_decoder, 0);
  // The intact frame decodes to the same downlink.
  Bytes out(kMaxMessageSize + 1);
  const long n = CobsDecode(good.data(), good.size(), out.data(), out.size());
  ASSERT_EQ(n, static_cast<long>(kDownlinkSize));
  Downlink back;
  ASSERT_EQ(DecodeDownlink(out.data(), kDownlinkSize, &back), DecodeError::kOk);
  EXPECT_EQ(back.seq, d.seq);
  EXPECT_EQ(back.run_id, d.run_id);
}

static_assert(CobsMaxEncodedSize(kDownlinkSize) == 97);
static_assert(CobsMaxEncodedSize(254) == 256);

}  // namespace
}  // namespace xvert::link
