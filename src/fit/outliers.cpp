#include "fit/outliers.h"

#include <algorithm>
#include <cmath>

#include "core/number_text.h"

namespace mrid {
namespace {

double median_of(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

constexpr std::size_t kTimesListed = 5;

// What each sample's residual is judged against: the median of the residuals
// one, two, … stroke periods away (the same phase in up to kPhaseNeighbours
// other cycles on each side: a median of 20 is settled, and a long record
// costs no more per sample), or of its four nearest neighbours when there
// are fewer than 3 cycles.
constexpr double kPhaseNeighbours = 10;

Eigen::VectorXd expected_residual(const Eigen::VectorXd& r, double period_samples) {
  const Eigen::Index n = r.size();
  Eigen::VectorXd out(n);
  const bool periodic = period_samples > 0 && n / period_samples >= 3.0;
  std::vector<double> others;
  for (Eigen::Index i = 0; i < n; ++i) {
    others.clear();
    if (periodic) {
      for (double k = std::max(-kPhaseNeighbours, -std::floor(i / period_samples)); k <= kPhaseNeighbours; ++k) {
        const auto j = static_cast<Eigen::Index>(std::llround(static_cast<double>(i) + k * period_samples));
        if (j >= n) break;
        if (j >= 0 && k != 0) others.push_back(r[j]);
      }
    } else {
      for (Eigen::Index j = std::max<Eigen::Index>(0, i - 2); j <= std::min(n - 1, i + 2); ++j)
        if (j != i) others.push_back(r[j]);
    }
    out[i] = others.empty() ? r[i] : median_of(others);
  }
  return out;
}

// A spike stands out of the measured force itself: beyond both samples two
// steps away by more than `margin`. A reversal that comes a sample early in
// one cycle (40 samples a cycle at 5 Hz and 200 Hz) leaves as large a
// residual, but the force runs monotonically through it.
bool stands_out(const Eigen::VectorXd& f, Eigen::Index i, double margin) {
  const Eigen::Index n = f.size();
  const double a = f[std::max<Eigen::Index>(0, i - 2)], b = f[std::min(n - 1, i + 2)];
  return f[i] > std::max(a, b) + margin || f[i] < std::min(a, b) - margin;
}

}  // namespace

Outliers find_outliers(const Eigen::VectorXd& residual_n, const Eigen::VectorXd& measured_n, long first_sample,
                       double sample_rate_hz, double stroke_hz) {
  Outliers o;
  if (residual_n.size() < 10 || !residual_n.allFinite()) return o;
  const Eigen::VectorXd deviation =
      residual_n - expected_residual(residual_n, stroke_hz > 0 ? sample_rate_hz / stroke_hz : 0.0);
  std::vector<double> d(deviation.begin(), deviation.end());
  const double center = median_of(d);
  for (double& x : d) x = std::abs(x - center);
  const double sd = 1.4826 * median_of(d);
  if (!(sd > 0)) return o;
  o.threshold_n = kOutlierSigmas * sd;
  bool in_burst = false;
  double outlying_squares = 0.0;
  for (Eigen::Index i = 0; i < residual_n.size(); ++i) {
    const bool out = std::abs(deviation[i] - center) > o.threshold_n && stands_out(measured_n, i, o.threshold_n);
    if (out) {
      ++o.samples;
      outlying_squares += residual_n[i] * residual_n[i];
      if (!in_burst) {
        ++o.bursts;
        if (o.times_s.size() < kTimesListed)
          o.times_s.push_back(static_cast<double>(first_sample + i) / sample_rate_hz);
      }
    }
    in_burst = out;
  }
  o.share = outlying_squares / residual_n.squaredNorm();
  return o;
}

std::optional<std::string> outlier_warning(const std::string& run, const Outliers& o) {
  if (o.samples == 0 || o.share < kOutlierShareWarned) return std::nullopt;
  std::string times;
  for (double t : o.times_s) times += (times.empty() ? "" : ", ") + general_text(t, 6) + " s";
  if (o.bursts > o.times_s.size()) times += ", …";
  return run + ": " + std::to_string(o.samples) + " sample" + (o.samples == 1 ? "" : "s") + " in " +
         std::to_string(o.bursts) + (o.bursts == 1 ? " burst" : " bursts") +
         " with a residual beyond " + general_text(kOutlierSigmas, 3) + " robust SDs (" +
         general_text(o.threshold_n, 3) + " N), " + general_text(100 * o.share, 3) + " % of the squared residual, at t = " + times +
         " from the run's first sample (a spike or dropout pulls a least-squares fit)";
}

}  // namespace mrid
