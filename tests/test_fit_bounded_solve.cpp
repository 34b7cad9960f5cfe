// solve_holding_bounds against closed-form bounded least-squares optima.
// Ceres first: glog's CHECK must give way to Catch's.
#include "fit/bounded_solve.h"
#undef CHECK

#include <catch2/catch.hpp>

#include <Eigen/Dense>

using namespace mrid::fit_internal;

namespace {

// r = M·θ − b: linear, so the optimum on any face of the box is a small
// least-squares problem solved exactly here.
struct Linear final : ceres::CostFunction {
  Eigen::MatrixXd M;
  Eigen::VectorXd b;
  Linear(Eigen::MatrixXd m, Eigen::VectorXd rhs) : M(std::move(m)), b(std::move(rhs)) {
    set_num_residuals(static_cast<int>(M.rows()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(M.cols()));
  }
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    const Eigen::Map<const Eigen::VectorXd> theta(p[0], M.cols());
    Eigen::Map<Eigen::VectorXd>(r, M.rows()) = M * theta - b;
    if (J && J[0])
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(J[0], M.rows(), M.cols()) = M;
    return true;
  }
};

ceres::Solver::Options options() {
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_QR;
  o.function_tolerance = 1e-14;
  o.parameter_tolerance = 1e-14;
  o.gradient_tolerance = 1e-16;
  o.max_num_iterations = 500;
  o.logging_type = ceres::SILENT;
  return o;
}

// Two nearly collinear columns: the unconstrained optimum has θ0 < 0, so with
// θ0 ≥ 0 the projected steps undershoot their predicted decrease.
Eigen::MatrixXd collinear() {
  Eigen::MatrixXd M(3, 2);
  M << 1.0, 1.0, 1.0, 1.05, 0.5, 0.47;
  return M;
}

}  // namespace

TEST_CASE("solve_holding_bounds: a parameter pressed on its bound ends at the bounded optimum") {
  const Eigen::MatrixXd M = collinear();
  const Eigen::Vector3d b(1.0, 1.3, 0.2);
  const Eigen::Vector2d free = M.colPivHouseholderQr().solve(b);
  REQUIRE(free[0] < 0.0);  // the bound is active
  // On the face θ0 = 0 the optimum is θ1 alone; KKT: the gradient pushes θ0 out.
  const double theta1 = M.col(1).dot(b) / M.col(1).squaredNorm();
  REQUIRE(M.col(0).dot(M.col(1) * theta1 - b) > 0.0);

  double theta[2] = {2.0, -1.0};
  ceres::Problem problem;
  problem.AddResidualBlock(new Linear(M, b), nullptr, theta);
  problem.SetParameterLowerBound(theta, 0, 0.0);
  const BoundedSolve s = solve_holding_bounds(problem, options(), {{theta, 2, 0, 0.0, INFINITY}});
  REQUIRE(s.summary.IsSolutionUsable());
  CHECK(theta[0] == 0.0);
  // The projected steps crawled and θ0 was held (Ceres 2.1's LM path here).
  CHECK(s.holds >= 1);
  // A linear least-squares problem: solvers reach it to rounding.
  CHECK(theta[1] == Approx(theta1).epsilon(1e-9));
}

TEST_CASE("solve_holding_bounds: a parameter held on its bound is released when the optimum is inside") {
  const Eigen::MatrixXd M = collinear();
  const Eigen::Vector3d b(1.0, 1.3, 0.2);
  const Eigen::Vector2d free = M.colPivHouseholderQr().solve(b);
  // θ0's bound below its free optimum: the solver may touch it on the way
  // (started beyond the optimum, across it), but it must not stay there.
  const double lower = free[0] - 0.5;
  double theta[2] = {lower, 3.0};
  ceres::Problem problem;
  problem.AddResidualBlock(new Linear(M, b), nullptr, theta);
  problem.SetParameterLowerBound(theta, 0, lower);
  const BoundedSolve s = solve_holding_bounds(problem, options(), {{theta, 2, 0, lower, INFINITY}});
  REQUIRE(s.summary.IsSolutionUsable());
  CHECK(theta[0] == Approx(free[0]).epsilon(1e-8));
  CHECK(theta[1] == Approx(free[1]).epsilon(1e-8));
  // Nothing is left held: the problem is as the caller made it.
  CHECK_FALSE(problem.HasManifold(theta));
}

TEST_CASE("solve_holding_bounds: whole blocks on their bounds are held and released") {
  // Two one-entry blocks (as the joint fit's shared parameters): x ≥ 1 binds,
  // y's optimum is free. r = (x + 2, x − y − 3): on x = 1, y = −2.
  struct Cost final : ceres::SizedCostFunction<2, 1, 1> {
    bool Evaluate(double const* const* p, double* r, double** J) const override {
      r[0] = p[0][0] + 2.0;
      r[1] = p[0][0] - p[1][0] - 3.0;
      if (J && J[0]) J[0][0] = 1.0, J[0][1] = 1.0;
      if (J && J[1]) J[1][0] = 0.0, J[1][1] = -1.0;
      return true;
    }
  };
  double x = 5.0, y = 0.0;
  ceres::Problem problem;
  problem.AddResidualBlock(new Cost, nullptr, &x, &y);
  problem.SetParameterLowerBound(&x, 0, 1.0);
  const BoundedSolve s = solve_holding_bounds(problem, options(), {{&x, 1, 0, 1.0, INFINITY}});
  REQUIRE(s.summary.IsSolutionUsable());
  CHECK(x == 1.0);
  // The cost (4.5) is the held residual's: the function tolerance (1e-14
  // relative) stops y once its residual² is ~1e-16, i.e. y within ~1e-8.
  CHECK(y == Approx(-2.0).epsilon(1e-6));
  CHECK_FALSE(problem.IsParameterBlockConstant(&x));
}

// The head pre-fit's judge (fit/head_prefit.h), fed the iteration summaries
// a solver would report.
#include "fit/head_prefit.h"

namespace {

ceres::IterationSummary step(int iteration, double cost, bool accepted) {
  ceres::IterationSummary s;
  s.iteration = iteration;
  s.cost = cost;
  s.step_is_successful = accepted;
  return s;
}

// Feeds iteration 0 at cost 100, then `steps` (each a cost and whether the
// step was accepted) as iterations 1, 2, …, and returns what the judge
// answered at each.
std::vector<ceres::CallbackReturnType> judge(ClosingAGap& g, const std::vector<std::pair<double, bool>>& steps) {
  std::vector<ceres::CallbackReturnType> out{g(step(0, 100.0, false))};
  int k = 0;
  for (const auto& [cost, accepted] : steps) out.push_back(g(step(++k, cost, accepted)));
  return out;
}

}  // namespace

TEST_CASE("a head pre-fit that has not lowered the cost by a tenth after 8 iterations is abandoned") {
  constexpr auto kGoOn = ceres::SOLVER_CONTINUE;
  SECTION("1.5 % lower after 8: stopped at the 8th, abandoned") {
    ClosingAGap g;
    const auto answers = judge(g, {{101, false}, {100.5, false}, {99.0, true}, {98.9, true}, {98.8, true},
                                   {98.7, true}, {98.6, true}, {98.5, true}});
    for (std::size_t k = 0; k + 1 < answers.size(); ++k) CHECK(answers[k] == kGoOn);
    CHECK(answers.back() == ceres::SOLVER_TERMINATE_SUCCESSFULLY);
    CHECK(g.abandoned());
  }
  SECTION("a tenth lower after 8, though the first five were rejected: it goes on, never asked again") {
    ClosingAGap g;
    const auto answers = judge(g, {{500, false}, {400, false}, {300, false}, {200, false}, {150, false},
                                   {95, true}, {92, true}, {89.9, true}, {89, true}, {50, true}});
    for (auto a : answers) CHECK(a == kGoOn);
    CHECK_FALSE(g.abandoned());
  }
  SECTION("a rejected trial's low cost is not progress") {
    ClosingAGap g;
    const auto answers = judge(g, {{99, true}, {99, true}, {99, true}, {99, true}, {99, true}, {99, true},
                                   {99, true}, {10, false}});
    CHECK(answers.back() == ceres::SOLVER_TERMINATE_SUCCESSFULLY);
    CHECK(g.abandoned());
  }
  SECTION("iterations count over solves, each solve's iteration 0 left out; once abandoned, every call stops") {
    ClosingAGap g;
    auto answers = judge(g, {{95, true}, {94, true}, {93, true}});
    answers.push_back(g(step(0, 93.0, false)));  // solve_holding_bounds solves again
    for (int k = 1; k <= 5; ++k) answers.push_back(g(step(k, 93.0 - 0.2 * k, true)));
    REQUIRE(answers.size() == 10);  // the last: the 8th step overall, the cost 92 of 100
    for (std::size_t k = 0; k + 1 < answers.size(); ++k) CHECK(answers[k] == kGoOn);
    CHECK(answers.back() == ceres::SOLVER_TERMINATE_SUCCESSFULLY);
    CHECK(g.abandoned());
    CHECK(g(step(0, 92.0, false)) == ceres::SOLVER_TERMINATE_SUCCESSFULLY);  // a solve after the stop
  }
  SECTION("a pre-fit that converges within 8 iterations is never judged") {
    ClosingAGap g;
    for (auto a : judge(g, {{99.9, true}, {99.8, true}})) CHECK(a == kGoOn);
    CHECK_FALSE(g.abandoned());
  }
}

// NoiseLevelStop (fit/noise_level_stop.h): the rule on fed iterations, then
// its promise on a real solve.
#include <ceres/autodiff_cost_function.h>
#include <ceres/covariance.h>
#include <random>

#include "fit/noise_level_stop.h"

namespace {

// An iteration at `cost` that lowered it by `change`, achieving `ratio` of
// the decrease its linear model predicted.
ceres::IterationSummary lowered(int iteration, double cost, double change, bool accepted = true,
                                double ratio = 1.0) {
  ceres::IterationSummary s = step(iteration, cost, accepted);
  s.cost_change = change;
  s.relative_decrease = ratio;
  return s;
}

// y = a·exp(b·t) + noise: a nonlinear fit whose residual (σ = 0.5) is large
// next to the curvature, so Gauss-Newton converges linearly to it.
struct Exponential {
  double t, y;
  template <class T>
  bool operator()(const T* p, T* r) const {
    using std::exp;
    r[0] = p[0] * exp(p[1] * t) - y;
    return true;
  }
};

}  // namespace

TEST_CASE("a solve stops once two accepted steps each lowered the cost by under 0.005 of the residual variance") {
  // 1002 residuals, 2 parameters: σ̂² = 2·cost/1000, so at cost 1000 the
  // threshold is 0.005·2 = 0.01.
  NoiseLevelStop stop(1002, 2);
  const auto go_on = [&](const ceres::IterationSummary& s) { return stop(s) == ceres::SOLVER_CONTINUE; };
  CHECK(go_on(lowered(0, 1000.0, 0.0)));
  CHECK(go_on(lowered(1, 1000.0, 50.0)));
  CHECK(go_on(lowered(2, 1000.0, 0.009)));  // one small step
  CHECK(go_on(lowered(3, 1000.0, 0.02)));   // not small: the count starts again
  CHECK(go_on(lowered(4, 1000.0, 0.009)));
  CHECK(go_on(lowered(5, 1000.5, -0.5, false)));         // a rejected trial between: no reset
  CHECK(go_on(lowered(6, 1000.0, 0.009, true, 0.1)));    // a crawl's step (a tenth of its prediction): neither
  CHECK_FALSE(stop.stopped());
  CHECK(stop(lowered(7, 1000.0, 0.009)) == ceres::SOLVER_TERMINATE_SUCCESSFULLY);
  CHECK(stop.stopped());
  // A new solve starts afresh.
  CHECK(go_on(lowered(0, 1000.0, 0.0)));
  CHECK_FALSE(stop.stopped());
  CHECK(go_on(lowered(1, 1000.0, 0.009)));
}

TEST_CASE("a crawl of small steps that achieve under a quarter of their prediction is not the noise level") {
  NoiseLevelStop stop(1002, 2);
  stop(lowered(0, 1000.0, 0.0));
  for (int k = 1; k <= 10; ++k) CHECK(stop(lowered(k, 1000.0, 0.001, true, 0.2)) == ceres::SOLVER_CONTINUE);
  CHECK_FALSE(stop.stopped());
}

TEST_CASE("a solve stopped at the noise level is within a tenth of a standard error of the optimum") {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::vector<Exponential> data;
  for (int k = 0; k < 400; ++k) {
    const double t = 2.0 * k / 399;
    data.push_back({t, 3.0 * std::exp(-1.3 * t) + noise(rng)});
  }
  const auto solve = [&](bool noise_level, double* p, int& iterations) {
    ceres::Problem problem;
    for (const auto& d : data)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Exponential, 1, 2>(new Exponential(d)), nullptr, p);
    ceres::Solver::Options o;
    o.function_tolerance = o.gradient_tolerance = o.parameter_tolerance = 1e-16;  // Ceres alone goes on
    o.max_num_iterations = 200;
    o.logging_type = ceres::SILENT;
    NoiseLevelStop stop(problem.NumResiduals(), problem.NumParameters());
    if (noise_level) o.callbacks.push_back(&stop);
    ceres::Solver::Summary s;
    ceres::Solve(o, &problem, &s);
    iterations = static_cast<int>(s.iterations.size()) - 1;
    if (noise_level) REQUIRE(stop.stopped());
    ceres::Covariance covariance({});
    std::vector<std::pair<const double*, const double*>> blocks{{p, p}};
    REQUIRE(covariance.Compute(blocks, &problem));
    Eigen::Matrix2d C;
    covariance.GetCovarianceBlock(p, p, C.data());
    return Eigen::Matrix2d(C * (2.0 * s.final_cost / (problem.NumResiduals() - 2)));
  };
  double stopped[2] = {0.5, 0.0}, converged[2] = {0.5, 0.0};  // far from a = 3, b = −1.3
  int stopped_iterations = 0, converged_iterations = 0;
  solve(true, stopped, stopped_iterations);
  const Eigen::Matrix2d C = solve(false, converged, converged_iterations);
  CHECK(stopped_iterations < converged_iterations);
  // The stopped point's distance from the optimum in standard errors (its
  // Mahalanobis length under the optimum's covariance).
  const Eigen::Vector2d d(stopped[0] - converged[0], stopped[1] - converged[1]);
  // Measured: 13 iterations against 23, 3e-6 standard errors apart.
  CHECK(std::sqrt(d.dot(C.inverse() * d)) < 0.1);
}
