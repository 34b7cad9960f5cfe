// Ceres's trust-region solvers project each step onto the parameter bounds
// but judge it by the decrease predicted for the unprojected step. With a
// parameter pressed against its bound (Spencer's k0 = 0, boucwen-tanh's
// c2 = 0) the ratio of actual to predicted decrease stays near 0.1, the
// trust region shrinks, and the solver crawls: 50–80 iterations on the real
// Spencer fits where 10–20 do. solve_holding_bounds stops such a crawl,
// holds the parameters that sit on a bound, solves on, and releases any a
// held parameter whose gradient points back into the box (the KKT
// condition), so the result is the bounded optimum it would have crawled to.
#pragma once
#include <ceres/ceres.h>

#include <vector>

namespace mrid::fit_internal {

// One bounded parameter: entry `index` of the parameter block `block` (of
// `size` entries), with its bounds as set on the problem.
struct BoundedEntry {
  double* block;
  int size, index;
  double lower, upper;
  bool at_bound() const { return block[index] <= lower || block[index] >= upper; }
};

struct BoundedSolve {
  ceres::Solver::Summary summary;  // of the last solve
  int iterations = 0;              // over all solves
  int holds = 0;                   // times parameters were held on their bounds
};

BoundedSolve solve_holding_bounds(ceres::Problem& problem, ceres::Solver::Options options,
                                  const std::vector<BoundedEntry>& bounded);

}  // namespace mrid::fit_internal
