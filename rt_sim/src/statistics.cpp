#include "xvert/sim/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace xvert::sim {

namespace {

double AsOrdered(double x) { return std::isnan(x) ? std::numeric_limits<double>::infinity() : x; }

}  // namespace

double Quantile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double h = p * static_cast<double>(sorted.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  // On an order statistic, or between equal ones (inf == inf too): no
  // interpolation, so that 0 * inf never makes a NaN.
  if (h == static_cast<double>(lo) || sorted[hi] == sorted[lo]) return sorted[lo];
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

MetricSummary Summarise(const std::vector<double>& values) {
  MetricSummary s;
  s.n = static_cast<int>(values.size());
  std::vector<double> sorted;
  double sum = 0.0;
  for (const double v : values) {
    sorted.push_back(AsOrdered(v));
    if (std::isfinite(v)) {
      ++s.n_finite;
      sum += v;
    }
  }
  std::sort(sorted.begin(), sorted.end());
  s.mean = s.n_finite > 0 ? sum / s.n_finite : std::numeric_limits<double>::quiet_NaN();
  s.p50 = Quantile(sorted, 0.50);
  s.p95 = Quantile(sorted, 0.95);
  s.worst = sorted.empty() ? std::numeric_limits<double>::quiet_NaN() : sorted.back();
  return s;
}

std::vector<double> Ranks(const std::vector<double>& values) {
  const std::size_t n = values.size();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return AsOrdered(values[a]) < AsOrdered(values[b]); });
  std::vector<double> r(n);
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j + 1 < n && AsOrdered(values[order[j + 1]]) == AsOrdered(values[order[i]])) ++j;
    const double mean_rank = 0.5 * static_cast<double>(i + j) + 1.0;
    for (std::size_t k = i; k <= j; ++k) r[order[k]] = mean_rank;
    i = j + 1;
  }
  return r;
}

double SpearmanRho(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = std::min(x.size(), y.size());
  if (n < 2) return std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> rx = Ranks(x), ry = Ranks(y);
  const double mean = 0.5 * static_cast<double>(n + 1);
  double sxy = 0.0, sxx = 0.0, syy = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    sxy += (rx[i] - mean) * (ry[i] - mean);
    sxx += (rx[i] - mean) * (rx[i] - mean);
    syy += (ry[i] - mean) * (ry[i] - mean);
  }
  if (sxx <= 0.0 || syy <= 0.0) return std::numeric_limits<double>::quiet_NaN();
  return sxy / std::sqrt(sxx * syy);
}

}  // namespace xvert::sim
