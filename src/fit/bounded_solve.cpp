#include "fit/bounded_solve.h"

#include <map>
#include <set>

namespace mrid::fit_internal {

namespace {

// Stops a solve once three successful steps in a row achieve under a quarter
// of their predicted decrease while some parameter sits on its bound.
class CrawlAtBound final : public ceres::IterationCallback {
 public:
  explicit CrawlAtBound(const std::vector<BoundedEntry>& bounded) : bounded_(bounded) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (s.iteration == 0 || !s.step_is_successful) return ceres::SOLVER_CONTINUE;
    slow_ = s.relative_decrease < 0.25 && any_at_bound() ? slow_ + 1 : 0;
    if (slow_ < 3) return ceres::SOLVER_CONTINUE;
    crawled_ = true;
    return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  }
  bool crawled() const { return crawled_; }

 private:
  bool any_at_bound() const {
    for (const auto& b : bounded_)
      if (b.at_bound()) return true;
    return false;
  }
  const std::vector<BoundedEntry>& bounded_;
  int slow_ = 0;
  bool crawled_ = false;
};

// Holds the given entries constant (a whole block constant, or a subset
// manifold), or releases every block when `held` is empty.
void hold(ceres::Problem& problem, const std::vector<BoundedEntry>& bounded, const std::set<std::size_t>& held) {
  std::map<double*, std::pair<int, std::vector<int>>> by_block;
  for (const auto& b : bounded) by_block[b.block].first = b.size;
  for (std::size_t i : held) by_block[bounded[i].block].second.push_back(bounded[i].index);
  for (auto& [block, entry] : by_block) {
    auto& [size, indices] = entry;
    problem.SetParameterBlockVariable(block);
    problem.SetManifold(block, nullptr);
    if (static_cast<int>(indices.size()) == size)
      problem.SetParameterBlockConstant(block);
    else if (!indices.empty())
      problem.SetManifold(block, new ceres::SubsetManifold(size, indices));
  }
}

// Whether the cost's gradient at the held entry points into the box: then
// the bound is not what stops it.
bool wants_inside(const BoundedEntry& b, double gradient) {
  return b.block[b.index] <= b.lower ? gradient < 0.0 : gradient > 0.0;
}

}  // namespace

BoundedSolve solve_holding_bounds(ceres::Problem& problem, ceres::Solver::Options options,
                                  const std::vector<BoundedEntry>& bounded) {
  constexpr int kMaxRounds = 4;
  BoundedSolve out;
  std::set<std::size_t> held;
  options.update_state_every_iteration = true;  // the callback looks at the values
  for (int round = 0; round < kMaxRounds; ++round) {
    CrawlAtBound crawl(bounded);
    ceres::Solver::Options o = options;
    if (round + 1 < kMaxRounds && !bounded.empty()) o.callbacks.push_back(&crawl);
    ceres::Solve(o, &problem, &out.summary);
    out.iterations += static_cast<int>(out.summary.iterations.size()) - 1;
    if (!out.summary.IsSolutionUsable()) break;
    if (crawl.crawled()) {
      for (std::size_t i = 0; i < bounded.size(); ++i)
        if (bounded[i].at_bound()) held.insert(i);
      hold(problem, bounded, held);
      ++out.holds;
      continue;
    }
    if (held.empty()) break;
    // Release the held entries to read their gradient; keep those the bound
    // really stops, and solve again if any wants back inside.
    hold(problem, bounded, {});
    std::vector<double*> blocks;
    problem.GetParameterBlocks(&blocks);
    std::map<double*, int> offset;
    int total = 0;
    for (double* b : blocks) {
      offset[b] = total;
      total += problem.ParameterBlockSize(b);
    }
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = blocks;
    double cost = 0.0;
    std::vector<double> gradient;
    if (!problem.Evaluate(eo, &cost, nullptr, &gradient, nullptr)) break;
    std::set<std::size_t> keep;
    for (std::size_t i : held)
      if (!wants_inside(bounded[i], gradient[static_cast<std::size_t>(offset[bounded[i].block] + bounded[i].index)]))
        keep.insert(i);
    if (keep.size() == held.size()) {
      held.clear();  // every held entry is a bounded optimum; the problem is released
      break;
    }
    held = keep;
    hold(problem, bounded, held);
  }
  if (!held.empty()) hold(problem, bounded, {});
  return out;
}

}  // namespace mrid::fit_internal
