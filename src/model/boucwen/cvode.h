// Reference integration of the Bouc-Wen hysteretic state in time with SUNDIALS
// CVODE (BDF, dense direct solver), for synthetic data and for validating the
// path integrator in model/boucwen.h.
#pragma once
#include <Eigen/Core>
#include <functional>

#include "model/boucwen/boucwen.h"

namespace mrid {

struct CvodeOptions {
  double rtol = 1e-10;
  double atol = 1e-12;
  long max_steps = 1000000;
  // Largest internal step [s]. The right-hand side has kinks where ẋ or z
  // changes sign, which a BDF error estimate can step across unnoticed; a cap
  // forces the integrator to resolve them. 0 = 1/20 of the smallest output spacing.
  double max_step_s = 0.0;
};

// z(t) at the given output times (ascending, first = initial time) for the
// time form ż = −γ|ẋ|z|z|^(n−1) − β ẋ|z|^n + A ẋ driven by velocity(t) [mm/s].
// Throws mrid::Error for times that are not strictly ascending (or fewer than
// one), and for any CVODE failure (the message names the CVODE flag and time).
Eigen::VectorXd integrate_z_cvode(const HysteresisShape& shape,
                                  const std::function<double(double)>& velocity_mm_s,
                                  const Eigen::VectorXd& times_s, double z0,
                                  const CvodeOptions& options = {});

}  // namespace mrid
