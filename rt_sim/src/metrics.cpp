#include "xvert/sim/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace xvert::sim {

std::vector<double> MedFilt1(const std::vector<double>& x, int n) {
  if (n < 1) throw std::invalid_argument("MedFilt1: window must be >= 1");
  const long len = static_cast<long>(x.size());
  // MATLAB: odd n -> x(k-(n-1)/2 : k+(n-1)/2); even n -> x(k-n/2 : k+n/2-1).
  const long before = n % 2 == 1 ? (n - 1) / 2 : n / 2;
  std::vector<double> y(x.size());
  if (len == 0) return y;
  auto at = [&](long i) { return (i >= 0 && i < len) ? x[static_cast<size_t>(i)] : 0.0; };
  // The window kept sorted as it slides: one value leaves, one enters
  // (a shift of at most n), instead of sorting n values at every sample.
  // The median taken is the same value a full sort gives.
  std::vector<double> w(static_cast<size_t>(n));
  auto rebuild = [&](long k) {
    for (long j = 0; j < n; ++j) w[static_cast<size_t>(j)] = at(k - before + j);
    std::sort(w.begin(), w.end());
  };
  rebuild(0);
  for (long k = 0; k < len; ++k) {
    if (k > 0) {
      const double out = at(k - 1 - before), in = at(k - before + n - 1);
      auto it = std::lower_bound(w.begin(), w.end(), out);
      if (it == w.end() || !(*it == out)) {
        rebuild(k);  // not found (NaN in the window): sort it afresh
      } else {
        w.erase(it);
        w.insert(std::upper_bound(w.begin(), w.end(), in), in);
      }
    }
    y[static_cast<size_t>(k)] =
        n % 2 == 1 ? w[static_cast<size_t>(n / 2)] : 0.5 * (w[static_cast<size_t>(n / 2 - 1)] + w[static_cast<size_t>(n / 2)]);
  }
  return y;
}

TrackingMetrics ComputeMetrics(const std::vector<double>& t, const std::vector<std::array<double, 4>>& q,
                               const std::vector<std::array<double, 4>>& q_ref,
                               const std::vector<std::array<double, 3>>& u, double t0, double t1,
                               int median_window) {
  const size_t n = t.size();
  if (q.size() != n || q_ref.size() != n || u.size() != n) throw std::invalid_argument("ComputeMetrics: length mismatch");
  TrackingMetrics m;
  std::array<std::vector<double>, 3> filt;
  for (int c = 0; c < 3; ++c) {
    std::vector<double> s(n);
    for (size_t k = 0; k < n; ++k) s[k] = u[k][static_cast<size_t>(c)];
    filt[static_cast<size_t>(c)] = MedFilt1(s, median_window);
  }
  std::array<double, 3> se_q{}, se_u{};
  int count = 0;
  for (size_t k = 0; k < n; ++k) {
    if (t[k] < t0 - 1e-9 || t[k] > t1 + 1e-9) continue;
    ++count;
    for (size_t c = 0; c < 3; ++c) {
      const double e = q_ref[k][c + 1] - q[k][c + 1];
      se_q[c] += e * e;
      const double r = u[k][c] - filt[c][k];
      se_u[c] += r * r;
    }
  }
  m.samples = count;
  if (count == 0) return m;
  for (size_t c = 0; c < 3; ++c) {
    m.rms_q[c] = std::sqrt(se_q[c] / count);
    m.mu[c] = std::sqrt(se_u[c] / count);
  }
  m.rms_q_mean = (m.rms_q[0] + m.rms_q[1] + m.rms_q[2]) / 3.0;
  m.mu_mean = (m.mu[0] + m.mu[1] + m.mu[2]) / 3.0;
  return m;
}

}  // namespace xvert::sim
