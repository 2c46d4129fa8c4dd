// Order statistics and rank correlation of a set of runs: what a Monte Carlo
// campaign reports of each metric (mean, median, 95th percentile, worst) and
// how much each dispersed parameter moves it (Spearman's rank correlation).
// Pure.
#pragma once

#include <vector>

namespace xvert::sim {

struct MetricSummary {
  int n = 0;         // values summarised
  int n_finite = 0;  // of which finite (a diverged flight gives NaN or inf)
  double mean = 0.0;  // of the finite values (NaN if none)
  double p50 = 0.0;   // percentiles and the worst over all values, a
  double p95 = 0.0;   // non-finite one counting as +inf
  double worst = 0.0;
};

// The p-quantile (0 <= p <= 1) of sorted values, linearly interpolated
// between order statistics (Hyndman and Fan's type 7, numpy's default).
double Quantile(const std::vector<double>& sorted, double p);

MetricSummary Summarise(const std::vector<double>& values);

// Ranks 1..n, ties given their mean rank.
std::vector<double> Ranks(const std::vector<double>& values);

// Spearman's rho: Pearson's correlation of the ranks; NaN when either side
// is constant. Non-finite values rank above every finite one.
double SpearmanRho(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace xvert::sim
