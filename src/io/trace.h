// One bench run as loaded from disk, already calibrated to engineering units.
#pragma once
#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <optional>

namespace mrid {

struct RunTrace {
  double current_a = 0.0;             // coil current [A]
  std::filesystem::path file;         // the file it came from (named in every error)
  double sample_rate_hz = 0.0;        // [Hz]
  Eigen::VectorXd displacement_mm;    // LVDT channel after calibration [mm]
  Eigen::VectorXd force_n;            // load-cell channel after calibration [N]
  Eigen::VectorXd current_series_a;   // per-sample coil current when it varies (a current
                                      // channel in a white-noise test); empty: current_a throughout
  std::optional<int> segment;         // which acquisition of `file` (manifest `segment`), if split
  std::optional<std::array<double, 2>> window_s;  // manifest `window_s`: [t0, t1] s from sample 0
  // 1-based place in the campaign as its user counts runs: a manifest's
  // [[run]] order (its messages' run[k]), a bench folder's ascending current.
  // Campaigns are sorted by current afterwards, so the place is kept here.
  // 0: not loaded by load_campaign (the run's position stands in).
  int number = 0;
};

}  // namespace mrid
