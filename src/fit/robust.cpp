#include "fit/robust.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.h"
#include "core/number_text.h"

namespace mrid {
namespace {

double median_abs(const Eigen::VectorXd& r) {
  std::vector<double> a(r.size());
  for (Eigen::Index i = 0; i < r.size(); ++i) a[static_cast<std::size_t>(i)] = std::abs(r[i]);
  const auto mid = a.begin() + static_cast<std::ptrdiff_t>(a.size() / 2);
  std::nth_element(a.begin(), mid, a.end());
  return *mid;
}

// The pseudo-observations settle within a few passes; they stop once no
// sample's target moves by more than a thousandth of the clip.
constexpr int kMaxPasses = 20;
constexpr double kSettled = 1e-3;

}  // namespace

RobustOutcome make_robust(ConditionedRun& run, bool thesis_force, const RunResidual& fit) {
  Eigen::VectorXd& force = thesis_force ? run.force_n : run.force_raw_n;
  const auto first = static_cast<Eigen::Index>(run.span.first);
  const auto count = static_cast<Eigen::Index>(run.span.count);
  const Eigen::VectorXd measured = force.segment(first, count);
  RobustOutcome o;
  for (o.passes = 1; o.passes <= kMaxPasses; ++o.passes) {
    // The fit's residual is against the current targets; against the
    // measured force it is the model minus the measurement.
    const Eigen::VectorXd target = force.segment(first, count);
    const Eigen::VectorXd to_target = fit(run);
    if (to_target.size() != count) throw Error(run.file + ": internal: the robust pass got a residual of another span");
    const Eigen::VectorXd model = target + to_target;
    const Eigen::VectorXd r = model - measured;
    if (o.passes == 1) o.outliers = find_outliers(r, measured, first, run.sample_rate_hz, run.stroke_frequency_hz);
    // The scale from the residual's median absolute value (about zero: the
    // fit's own offset f0 centres it), fixed within a pass.
    const double sd = 1.4826 * median_abs(r);
    if (!(sd > 0)) break;
    o.clip_n = kHuberC * sd;
    const Eigen::VectorXd next = model - r.cwiseMax(-o.clip_n).cwiseMin(o.clip_n);
    o.clipped = static_cast<std::size_t>((r.array().abs() > o.clip_n).count());
    force.segment(first, count) = next;
    if ((next - target).cwiseAbs().maxCoeff() <= kSettled * o.clip_n) break;
  }
  o.passes = std::min(o.passes, kMaxPasses);
  run.pseudo_observations = true;
  return o;
}

}  // namespace mrid
