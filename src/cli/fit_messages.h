// What `mrid fit` tells of a finished fit besides its table: warnings (each
// run's conditioning and identifiability, the joint model's) and the fits
// that did not converge. Shared by the command and the Python module's
// mrid.fit, so both say the same.
#pragma once
#include <string>
#include <vector>

#include "fit/fit_json.h"

namespace mrid::cli {

namespace fit_messages_detail {

template <class Run>
std::string run_where(const Run& r) {
  return r.file + (r.segment ? " (segment " + std::to_string(*r.segment) + ")" : "");
}

template <class Runs>
void add_run_warnings(const Runs& runs, std::vector<std::string>& out) {
  for (const auto& r : runs) {
    for (const std::string& w : r.warnings) out.push_back(w);
    for (const std::string& why : r.identifiability.problems) out.push_back(run_where(r) + ": poorly identified: " + why);
  }
}

template <class Runs, class Joint>
void add_unconverged(const Runs& runs, const Joint& joint, std::vector<std::string>& out) {
  for (const auto& r : runs)
    if (!r.converged) out.push_back("fit did not converge for " + run_where(r) + " (" + r.termination + ")");
  if (!joint.converged) out.push_back("joint model did not converge (" + joint.termination + ")");
}

}  // namespace fit_messages_detail

inline std::vector<std::string> fit_warnings(const FitRecord& record) {
  std::vector<std::string> out;
  if (!record.family) {
    fit_messages_detail::add_run_warnings(record.summary.runs, out);
    return out;
  }
  fit_messages_detail::add_run_warnings(record.family->runs, out);
  // Runs with a current channel: conditioning warnings (no per-run fit).
  for (const FamilyVaryingRun& v : record.family->varying) out.insert(out.end(), v.warnings.begin(), v.warnings.end());
  // The joint model of runs with a current channel has standard errors of its own.
  for (const std::string& why : record.family->joint.identifiability.problems)
    out.push_back("joint model: poorly identified: " + why);
  return out;
}

// Empty when every fit converged.
inline std::vector<std::string> unconverged_fits(const FitRecord& record) {
  std::vector<std::string> out;
  if (record.family)
    fit_messages_detail::add_unconverged(record.family->runs, record.family->joint, out);
  else
    fit_messages_detail::add_unconverged(record.summary.runs, record.summary.joint, out);
  return out;
}

}  // namespace mrid::cli
