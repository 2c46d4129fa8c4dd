// The paper's published results (Athayde et al., Robotics 2024, Tables 1-4),
// printed beside ours as the yardstick. Reference values, not results.
#pragma once

#include <array>

namespace xvert::sim::paper {

struct TableRow {
  const char* controller;
  std::array<double, 3> rms_q;
  double rms_q_mean;
  std::array<double, 3> mu;
  double mu_mean;
};

// Table 1: simulation (4.4.1).
inline constexpr std::array<TableRow, 3> kTable1{{
    {"BNC", {0.0133, 0.0139, 0.0116}, 0.0129, {0.0273, 0.0176, 0.0104}, 0.0184},
    {"NDI", {0.0178, 0.0072, 0.0221}, 0.0157, {0.0122, 0.0216, 0.0011}, 0.0116},
    {"INDI", {0.0171, 0.0119, 0.0166}, 0.0152, {0.0012, 0.0007, 0.0001}, 0.0007},
}};

// Table 2: hardware in the loop (4.4.2).
inline constexpr std::array<TableRow, 3> kTable2{{
    {"BNC", {0.0246, 0.0215, 0.0142}, 0.0201, {0.0295, 0.0182, 0.0108}, 0.0195},
    {"NDI", {0.0201, 0.0117, 0.0227}, 0.0182, {0.0117, 0.0083, 0.0011}, 0.0070},
    {"INDI", {0.0212, 0.0143, 0.0188}, 0.0181, {0.0028, 0.0011, 0.0003}, 0.0014},
}};

// Tables 3 and 4: experimental flight (5.5).
inline constexpr std::array<TableRow, 3> kTables34{{
    {"BNC", {0.0219, 0.0292, 0.0149}, 0.0220, {0.0056, 0.0213, 0.0018}, 0.0095},
    {"NDI", {0.0071, 0.0264, 0.0115}, 0.0150, {0.0144, 0.0156, 0.0012}, 0.0104},
    {"INDI", {0.0271, 0.0352, 0.0232}, 0.0285, {0.0039, 0.0018, 0.0002}, 0.0020},
}};

// Trim and control effectiveness (3.1-3.3, (48)).
inline constexpr double kOmega0 = 1167.167;
inline constexpr double kTauT0 = 0.831;
inline constexpr double kOmegaMax = 1367.665;

}  // namespace xvert::sim::paper
