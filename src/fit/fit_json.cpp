#include "fit/fit_json.h"

#include <algorithm>

#include <cmath>
#include <fstream>
#include <iomanip>

#include "core/atomic_file.h"
#include "core/error.h"

namespace mrid {

using nlohmann::json;

namespace {

// JSON has no NaN: unknown values (e.g. a standard error that could not be
// computed) are written as null and read back as NaN.
json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json params_json(const BoucWenParams& p) {
  return {{"gamma", number(p.gamma)}, {"beta", number(p.beta)}, {"A", number(p.A)},
          {"c0", number(p.c0)},       {"k0", number(p.k0)},     {"alpha", number(p.alpha)},
          {"f0", number(p.f0)},       {"n", number(p.n)}};
}

// The fitted window, in samples and in seconds from the record's first sample.
template <class Fit>
json span_json(const Fit& f) {
  json j = {{"first_sample", f.span_first}, {"count", f.span_count},
            {"cycles", f.span_cycles}, {"source", f.span_source}};
  if (f.sample_rate_hz > 0) {
    j["t0_s"] = static_cast<double>(f.span_first) / f.sample_rate_hz;
    j["t1_s"] = static_cast<double>(f.span_first + f.span_count) / f.sample_rate_hz;
  }
  return j;
}

json identifiability_json(const Identifiability& id) {
  json corr = json::array();
  for (Eigen::Index i = 0; i < id.correlation.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index k = 0; k < id.correlation.cols(); ++k) row.push_back(number(id.correlation(i, k)));
    corr.push_back(row);
  }
  return {{"poorly_identified", id.poor()}, {"problems", id.problems},
          {"parameters", id.names}, {"correlation", corr}};
}

Identifiability identifiability_from_json(const json& j) {
  Identifiability id;
  if (!j.is_object()) return id;
  id.names = j.value("parameters", std::vector<std::string>{});
  id.problems = j.value("problems", std::vector<std::string>{});
  const auto p = static_cast<Eigen::Index>(id.names.size());
  id.correlation = Eigen::MatrixXd::Constant(p, p, NAN);
  if (j.contains("correlation") && j["correlation"].is_array())
    for (Eigen::Index i = 0; i < p && i < static_cast<Eigen::Index>(j["correlation"].size()); ++i)
      for (Eigen::Index k = 0; k < p && k < static_cast<Eigen::Index>(j["correlation"][i].size()); ++k)
        if (j["correlation"][i][k].is_number()) id.correlation(i, k) = j["correlation"][i][k].get<double>();
  return id;
}

json stroke_json(const Stroke& s) {
  return {{"frequency_hz", s.frequency_hz}, {"amplitude_mm", s.amplitude_mm}};
}

json strokes_json(const std::vector<Stroke>& strokes) {
  json a = json::array();
  for (const Stroke& s : strokes) a.push_back(stroke_json(s));
  return a;
}

// What every run's record holds, whatever the model family.
template <class Fit>
json run_meta_json(const Fit& f) {
  json j = {{"current_a", f.current_a},
            {"file", f.file},
            {"rmse_n", number(f.rmse_n)},
            {"nrmse", number(f.nrmse)},
            {"r2", number(f.r2)},
            {"converged", f.converged},
            {"termination", f.termination},
            {"iterations", f.iterations},
            {"seconds", f.seconds},
            {"prelude_cycles", f.prelude_cycles},
            {"sample_rate_hz", f.sample_rate_hz},
            {"cutoff_hz", f.cutoff_hz},
            {"x_offset_mm", f.x_offset_mm},
            {"stroke", f.stroke.frequency_hz > 0 ? json{{"frequency_hz", f.stroke.frequency_hz},
                                                        {"amplitude_mm", f.stroke.amplitude_mm}}
                                                  : json(nullptr)},  // null: the record has no stroke
            {"span", span_json(f)},
            {"identifiability", identifiability_json(f.identifiability)},
            {"warnings", f.warnings}};
  if (f.segment) j["segment"] = *f.segment;
  return j;
}

struct Reader {
  const std::string& file;

  const json& at(const json& j, const std::string& key, const std::string& where) const {
    if (!j.is_object() || !j.contains(key))
      throw Error(file + ": missing key '" + where + key + "'");
    return j.at(key);
  }
  double num(const json& j, const std::string& key, const std::string& where = "") const {
    const json& v = at(j, key, where);
    if (v.is_null()) return NAN;
    if (!v.is_number()) throw Error(file + ": key '" + where + key + "' is not a number");
    return v.get<double>();
  }
  std::vector<double> nums(const json& j, const std::string& key, const std::string& where) const {
    const json& v = at(j, key, where);
    if (!v.is_array()) throw Error(file + ": key '" + where + key + "' is not an array");
    std::vector<double> out;
    for (const json& e : v) {
      if (!e.is_number()) throw Error(file + ": key '" + where + key + "' holds a non-number");
      out.push_back(e.get<double>());
    }
    return out;
  }
  BoucWenParams params(const json& j, const std::string& where) const {
    return {num(j, "gamma", where), num(j, "beta", where), num(j, "A", where),
            num(j, "c0", where),    num(j, "k0", where),   num(j, "alpha", where),
            num(j, "f0", where),    num(j, "n", where)};
  }
};

template <class Fit>
void read_run_meta(const Reader& rd, const json& jr, const std::string& where, Fit& f) {
  f.current_a = rd.num(jr, "current_a", where);
  f.file = jr.value("file", "");
  f.rmse_n = jr.contains("rmse_n") ? rd.num(jr, "rmse_n", where) : NAN;
  f.nrmse = jr.contains("nrmse") ? rd.num(jr, "nrmse", where) : NAN;
  f.r2 = jr.contains("r2") ? rd.num(jr, "r2", where) : NAN;
  f.converged = jr.value("converged", false);
  f.termination = jr.value("termination", "");
  f.iterations = jr.value("iterations", 0);
  f.seconds = jr.value("seconds", 0.0);
  f.prelude_cycles = jr.value("prelude_cycles", 0);
  if (jr.contains("span") && jr["span"].is_object()) {
    f.span_first = jr["span"].value("first_sample", 0L);
    f.span_count = jr["span"].value("count", 0L);
    f.span_cycles = jr["span"].value("cycles", 0);
    f.span_source = jr["span"].value("source", "");
  }
  f.sample_rate_hz = jr.value("sample_rate_hz", 0.0);
  f.cutoff_hz = jr.value("cutoff_hz", 0.0);
  f.x_offset_mm = jr.value("x_offset_mm", 0.0);
  if (jr.contains("segment") && jr["segment"].is_number_integer()) f.segment = jr["segment"].get<int>();
  if (jr.contains("stroke") && jr["stroke"].is_object())
    f.stroke = {jr["stroke"].value("frequency_hz", 0.0), jr["stroke"].value("amplitude_mm", 0.0)};
  else
    f.stroke = {0.0, 0.0};  // null: the record has no stroke (Stroke's default is the bench's)
  if (jr.contains("identifiability")) f.identifiability = identifiability_from_json(jr["identifiability"]);
  f.warnings = jr.value("warnings", std::vector<std::string>{});
}

}  // namespace

json to_json(const JointFit& joint) {
  const CurrentModel& m = joint.model;
  return {{"n", m.shape.n}, {"A", m.shape.A}, {"beta", m.shape.beta}, {"gamma", m.shape.gamma},
          {"c0", m.c0}, {"f0", m.f0}, {"alpha_poly", m.alpha.coefficients},
          {"k0_poly", m.k0.coefficients}, {"log_A_poly", m.log_A.coefficients},
          {"c0_poly", m.c0_poly.coefficients}, {"converged", joint.converged},
          {"termination", joint.termination}, {"iterations", joint.iterations},
          {"rmse_n", number(joint.rmse_n)}, {"seconds", joint.seconds}};
}

json to_json(const FamilyJointFit& joint) {
  const Family& f = *joint.model.family;
  json params = json::object();
  for (int i = 0; i < f.parameter_count(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    json& p = params[f.parameters()[k].name] = {{"coefficients", joint.model.coefficients[k]},
                                                {"link", joint.model.log_link[k] ? "log" : "identity"}};
    if (k < joint.std_errors.size()) {
      p["std_errors"] = json::array();
      for (double se : joint.std_errors[k]) p["std_errors"].push_back(number(se));
    }
  }
  json j = {{"family", f.name()}, {"parameters", params}, {"converged", joint.converged},
            {"termination", joint.termination}, {"iterations", joint.iterations},
            {"rmse_n", number(joint.rmse_n)}, {"seconds", joint.seconds}};
  if (std::isfinite(joint.eta_per_s))
    j["current_lag"] = {{"eta_per_s", joint.eta_per_s},
                        {"corner_hz", joint.eta_per_s / (2.0 * M_PI)},
                        {"std_error_per_s", number(joint.eta_std_error)},
                        {"fixed", joint.eta_fixed}};
  if (!joint.identifiability.names.empty()) j["identifiability"] = identifiability_json(joint.identifiability);
  if (!joint.levels.empty()) {
    json levels = json::array();
    for (const FamilyJointFit::Level& l : joint.levels) {
      json values = json::object(), errors = json::object();
      for (std::size_t k = 0; k < f.parameters().size() && k < l.value.size(); ++k) {
        values[f.parameters()[k].name] = number(l.value[k]);
        errors[f.parameters()[k].name] = number(l.std_error[k]);
      }
      levels.push_back({{"current_a", l.current_a}, {"values", values}, {"std_errors", errors}});
    }
    j["levels"] = levels;
  }
  return j;
}

FamilyJointFit family_joint_from_json(const json& m, const std::string& file) {
  const Reader rd{file};
  const std::string name = rd.at(m, "family", "model.").get<std::string>();
  const Family* f = find_family(name);
  if (!f) throw Error(file + ": model.family '" + name + "' is not a model family (" + family_names() + ")");
  FamilyJointFit j;
  j.model.family = f;
  const json& params = rd.at(m, "parameters", "model.");
  for (const ParameterSpec& spec : f->parameters()) {
    const std::string where = "model.parameters." + spec.name + ".";
    const json& p = rd.at(params, spec.name, "model.parameters.");
    j.model.coefficients.push_back(rd.nums(p, "coefficients", where));
    if (j.model.coefficients.back().empty()) throw Error(file + ": key '" + where + "coefficients' is empty");
    j.model.log_link.push_back(p.value("link", "identity") == "log");
    if (p.contains("std_errors")) {
      j.std_errors.emplace_back();
      for (const json& se : p["std_errors"]) j.std_errors.back().push_back(se.is_number() ? se.get<double>() : NAN);
    }
  }
  if (j.std_errors.size() != j.model.coefficients.size()) j.std_errors.clear();
  if (m.contains("identifiability")) j.identifiability = identifiability_from_json(m["identifiability"]);
  if (m.contains("levels") && m["levels"].is_array())
    for (const json& l : m["levels"]) {
      FamilyJointFit::Level level;
      level.current_a = rd.num(l, "current_a", "model.levels[].");
      for (const ParameterSpec& spec : f->parameters()) {
        const auto value_of = [&](const char* key) {
          return l.contains(key) && l[key].contains(spec.name) && l[key][spec.name].is_number()
                     ? l[key][spec.name].get<double>() : NAN;
        };
        level.value.push_back(value_of("values"));
        level.std_error.push_back(value_of("std_errors"));
      }
      j.levels.push_back(std::move(level));
    }
  j.converged = m.value("converged", true);
  j.termination = m.value("termination", "");
  j.iterations = m.value("iterations", 0);
  j.rmse_n = m.contains("rmse_n") ? rd.num(m, "rmse_n", "model.") : NAN;
  j.seconds = m.value("seconds", 0.0);
  if (m.contains("current_lag")) {
    const json& lag = m["current_lag"];
    j.eta_per_s = rd.num(lag, "eta_per_s", "model.current_lag.");
    if (!(j.eta_per_s > 0)) throw Error(file + ": key 'model.current_lag.eta_per_s' must be > 0");
    j.eta_std_error = lag.contains("std_error_per_s") && lag["std_error_per_s"].is_number()
                          ? lag["std_error_per_s"].get<double>() : NAN;
    j.eta_fixed = lag.value("fixed", false);
  }
  return j;
}

namespace {

json named(const Family& f, const std::vector<double>& v) {
  json j = json::object();
  for (std::size_t i = 0; i < v.size() && i < f.parameters().size(); ++i) j[f.parameters()[i].name] = number(v[i]);
  return j;
}

json family_json(const Family& f) {
  json params = json::array();
  for (const ParameterSpec& p : f.parameters())
    params.push_back({{"name", p.name}, {"unit", p.unit}, {"description", p.description},
                      {"default_degree", p.current_degree}, {"link", p.log_link ? "log" : "identity"}});
  return {{"name", f.name()}, {"force", f.summary()}, {"gauge", f.gauge()}, {"parameters", params}};
}

void write_family(json& j, const FamilyFitSummary& s) {
  const Family& f = *s.family;
  json runs = json::array();
  for (const FamilyRunFit& r : s.runs) {
    runs.push_back(run_meta_json(r));
    runs.back()["params"] = named(f, r.value);
    runs.back()["std_error"] = named(f, r.std_error);
  }
  json varying = json::array();
  for (const FamilyVaryingRun& v : s.varying) {
    json e = {{"file", v.file},
              {"current", {{"channel", true}, {"min_a", v.current_min_a}, {"max_a", v.current_max_a},
                           {"mean_a", v.current_a}}},
              {"stroke", v.has_stroke ? json{{"frequency_hz", v.stroke.frequency_hz},
                                             {"amplitude_mm", v.stroke.amplitude_mm}}
                                      : json(nullptr)},
              {"span", {{"first_sample", v.span_first}, {"count", v.span_count}, {"source", v.span_source},
                        {"t0_s", static_cast<double>(v.span_first) / v.sample_rate_hz},
                        {"t1_s", static_cast<double>(v.span_first + v.span_count) / v.sample_rate_hz}}},
              {"sample_rate_hz", v.sample_rate_hz},
              {"cutoff_hz", v.cutoff_hz},
              {"x_offset_mm", v.x_offset_mm},
              {"rmse_n", number(v.rmse_n)},
              {"nrmse", number(v.nrmse)},
              {"r2", number(v.r2)},
              {"warnings", v.warnings}};
    if (v.segment) e["segment"] = *v.segment;
    varying.push_back(std::move(e));
  }
  j["family"] = family_json(f);
  j["gauge"] = f.gauge();
  j["runs"] = runs;
  // Runs with a current channel: fitted by the joint model only, no per-run parameters.
  j["varying_current_runs"] = varying;
  j["model"] = to_json(s.joint);
  j["converged"] = s.all_converged();
  j["seconds"] = s.seconds;
}

FamilyFitSummary read_family(const Reader& rd, const json& j) {
  FamilyFitSummary s;
  s.joint = family_joint_from_json(rd.at(j, "model", ""), rd.file);
  s.family = s.joint.model.family;
  const json& runs = rd.at(j, "runs", "");
  if (!runs.is_array()) throw Error(rd.file + ": key 'runs' is not an array");
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const std::string where = "runs[" + std::to_string(i) + "].";
    FamilyRunFit r;
    read_run_meta(rd, runs[i], where, r);
    const json& params = rd.at(runs[i], "params", where);
    for (const ParameterSpec& p : s.family->parameters()) {
      r.value.push_back(rd.num(params, p.name, where + "params."));
      r.std_error.push_back(runs[i].contains("std_error") && runs[i]["std_error"].contains(p.name)
                                ? rd.num(runs[i]["std_error"], p.name, where + "std_error.")
                                : NAN);
    }
    s.runs.push_back(std::move(r));
  }
  if (j.contains("varying_current_runs") && j["varying_current_runs"].is_array()) {
    const json& vr = j["varying_current_runs"];
    for (std::size_t i = 0; i < vr.size(); ++i) {
      const std::string where = "varying_current_runs[" + std::to_string(i) + "].";
      const json& e = vr[i];
      FamilyVaryingRun v;
      v.file = rd.at(e, "file", where).get<std::string>();
      if (e.contains("segment")) v.segment = e["segment"].get<int>();
      const json& c = rd.at(e, "current", where);
      v.current_min_a = rd.num(c, "min_a", where + "current.");
      v.current_max_a = rd.num(c, "max_a", where + "current.");
      v.current_a = rd.num(c, "mean_a", where + "current.");
      v.has_stroke = e.contains("stroke") && e["stroke"].is_object();
      if (v.has_stroke) v.stroke = {rd.num(e["stroke"], "frequency_hz", where + "stroke."),
                                    rd.num(e["stroke"], "amplitude_mm", where + "stroke.")};
      const json& span = rd.at(e, "span", where);
      v.span_first = span.value("first_sample", 0L);
      v.span_count = span.value("count", 0L);
      v.span_source = span.value("source", "");
      v.sample_rate_hz = rd.num(e, "sample_rate_hz", where);
      v.cutoff_hz = rd.num(e, "cutoff_hz", where);
      v.x_offset_mm = e.value("x_offset_mm", 0.0);
      v.rmse_n = e.contains("rmse_n") && e["rmse_n"].is_number() ? e["rmse_n"].get<double>() : NAN;
      v.nrmse = e.contains("nrmse") && e["nrmse"].is_number() ? e["nrmse"].get<double>() : NAN;
      v.r2 = e.contains("r2") && e["r2"].is_number() ? e["r2"].get<double>() : NAN;
      if (e.contains("warnings")) v.warnings = e["warnings"].get<std::vector<std::string>>();
      s.varying.push_back(std::move(v));
    }
  }
  s.seconds = j.value("seconds", 0.0);
  return s;
}

json degree_search_json(const DegreeSearch& d) {
  json trials = json::array();
  for (const DegreeTrial& t : d.trials) {
    json e = {{"round", t.round}, {"parameter", t.parameter}, {"degree", t.degree},
              {"joint_coefficients", t.coefficients}, {"cv_nrmse_mean", number(t.cv_nrmse)},
              {"cv_nrmse_worst", number(t.cv_nrmse_worst)}, {"accepted", t.accepted}};
    if (!t.error.empty()) e["error"] = t.error;
    trials.push_back(e);
  }
  return {{"rule", "greedy: each round lowers one parameter's degree by one or to 0; the lowest mean "
                   "held-out NRMSE is kept when within 1 % of the best layout so far"},
          {"start", d.start}, {"chosen", d.chosen}, {"fixed_by_user", d.fixed},
          {"start_joint_coefficients", d.start_coefficients}, {"joint_coefficients", d.coefficients},
          {"start_cv_nrmse_mean", number(d.start_cv_nrmse)}, {"start_cv_nrmse_worst", number(d.start_cv_nrmse_worst)},
          {"cv_nrmse_mean", number(d.cv_nrmse)}, {"cv_nrmse_worst", number(d.cv_nrmse_worst)},
          {"trials", trials}, {"seconds", d.seconds}, {"note", d.note}};
}

std::map<std::string, int> degree_map(const Reader& rd, const json& j, const std::string& key, const std::string& where) {
  const json& m = rd.at(j, key, where);
  if (!m.is_object()) throw Error(rd.file + ": key '" + where + key + "' is not an object");
  std::map<std::string, int> out;
  for (const auto& [name, v] : m.items()) {
    if (!v.is_number_integer()) throw Error(rd.file + ": key '" + where + key + "." + name + "' is not an integer");
    out[name] = v.get<int>();
  }
  return out;
}

DegreeSearch degree_search_from_json(const Reader& rd, const json& j) {
  const std::string where = "model_selection.degrees.";
  DegreeSearch d;
  d.start = degree_map(rd, j, "start", where);
  d.chosen = degree_map(rd, j, "chosen", where);
  if (j.contains("fixed_by_user")) {
    if (!j["fixed_by_user"].is_array()) throw Error(rd.file + ": key '" + where + "fixed_by_user' is not an array");
    for (const json& name : j["fixed_by_user"]) {
      if (!name.is_string()) throw Error(rd.file + ": key '" + where + "fixed_by_user' holds a non-string");
      d.fixed.push_back(name.get<std::string>());
    }
  }
  d.note = j.value("note", "");
  d.start_coefficients = j.value("start_joint_coefficients", 0);
  d.coefficients = j.value("joint_coefficients", 0);
  d.start_cv_nrmse = rd.num(j, "start_cv_nrmse_mean", where);
  d.start_cv_nrmse_worst = rd.num(j, "start_cv_nrmse_worst", where);
  d.cv_nrmse = rd.num(j, "cv_nrmse_mean", where);
  d.cv_nrmse_worst = rd.num(j, "cv_nrmse_worst", where);
  d.seconds = j.value("seconds", 0.0);
  if (j.contains("trials") && j["trials"].is_array())
    for (std::size_t i = 0; i < j["trials"].size(); ++i) {
      const json& e = j["trials"][i];
      const std::string w = where + "trials[" + std::to_string(i) + "].";
      DegreeTrial t;
      t.round = e.value("round", 0);
      t.parameter = rd.at(e, "parameter", w).get<std::string>();
      t.degree = e.value("degree", 0);
      t.coefficients = e.value("joint_coefficients", 0);
      t.cv_nrmse = rd.num(e, "cv_nrmse_mean", w);
      t.cv_nrmse_worst = rd.num(e, "cv_nrmse_worst", w);
      t.accepted = e.value("accepted", false);
      t.error = e.value("error", "");
      d.trials.push_back(std::move(t));
    }
  return d;
}

json selection_json(const ModelSelection& m) {
  json scores = json::array();
  for (const FamilyScore& s : m.scores) {
    json j = {{"family", s.family}, {"parameters", s.parameters}, {"joint_coefficients", s.coefficients},
              {"fit_rmse_n", number(s.fit_rmse_n)}, {"fit_nrmse_mean", number(s.fit_nrmse)},
              {"cv_nrmse_mean", number(s.cv_nrmse)}, {"cv_nrmse_worst", number(s.cv_nrmse_worst)},
              {"converged", s.converged}, {"seconds", s.seconds}};
    if (!s.error.empty()) j["error"] = s.error;
    scores.push_back(j);
  }
  json j = {{"method", m.method}, {"folds", m.folds}, {"families", scores}, {"chosen", m.chosen},
            {"rule", "lowest mean held-out NRMSE; within 1 % of it, the fewest joint coefficients"},
            {"seconds", m.seconds}};
  if (m.degrees) j["degrees"] = degree_search_json(*m.degrees);
  return j;
}

ModelSelection selection_from_json(const Reader& rd, const json& j) {
  ModelSelection m;
  m.method = j.value("method", "");
  m.folds = j.value("folds", 0);
  m.seconds = j.value("seconds", 0.0);
  m.chosen = rd.at(j, "chosen", "model_selection.").get<std::string>();
  if (j.contains("families") && j["families"].is_array())
    for (std::size_t i = 0; i < j["families"].size(); ++i) {
      const json& f = j["families"][i];
      const std::string where = "model_selection.families[" + std::to_string(i) + "].";
      FamilyScore s;
      s.family = rd.at(f, "family", where).get<std::string>();
      s.parameters = f.value("parameters", 0);
      s.coefficients = f.value("joint_coefficients", 0);
      s.fit_rmse_n = rd.num(f, "fit_rmse_n", where);
      s.fit_nrmse = rd.num(f, "fit_nrmse_mean", where);
      s.cv_nrmse = rd.num(f, "cv_nrmse_mean", where);
      s.cv_nrmse_worst = rd.num(f, "cv_nrmse_worst", where);
      s.converged = f.value("converged", false);
      s.seconds = f.value("seconds", 0.0);
      s.error = f.value("error", "");
      m.scores.push_back(std::move(s));
    }
  if (j.contains("degrees")) m.degrees = degree_search_from_json(rd, j["degrees"]);  // absent in older fit.json files
  return m;
}

}  // namespace

json to_json(const FitRecord& r) {
  json runs = json::array();
  for (const RunFit& f : r.summary.runs) {
    runs.push_back(run_meta_json(f));
    runs.back()["params"] = params_json(f.params.value);
    runs.back()["std_error"] = params_json(f.params.std_error);
  }
  auto residuals = [&](const PolynomialFit& p) { return json(p.residuals); };
  json j = {
      {"tool", {{"name", "mrid"}, {"version", r.tool_version}}},
      {"campaign", {{"name", r.campaign_name}, {"source", r.campaign_source.string()}}},
      {"conditioning",
       {{"cutoff_hz", r.cutoff_hz}, {"zero_phase", r.zero_phase}, {"thesis", r.thesis},
        {"filter", "2nd-order Butterworth low-pass"},
        {"velocity", r.thesis ? "backward differences" : "central differences"}}},
      {"gauge", r.thesis ? "none (thesis mode: all seven parameters free)" : kGaugeDescription},
      {"units", {{"displacement", "mm"}, {"velocity", "mm/s"}, {"force", "N"},
                 {"current", "A"}, {"time", "s"}}},
      {"stroke", r.has_single_stroke() ? stroke_json(r.stroke) : json(nullptr)},
      {"strokes", strokes_json(r.strokes)},
      {"runs", runs},
      {"polynomials",
       {{"alpha", {{"coefficients", r.summary.alpha_poly.poly.coefficients},
                   {"residuals", residuals(r.summary.alpha_poly)}}},
        {"k0", {{"coefficients", r.summary.k0_poly.poly.coefficients},
                {"residuals", residuals(r.summary.k0_poly)}}}}},
      {"model", to_json(r.summary.joint)},
      {"converged", r.summary.all_converged()},
      {"seconds", r.summary.seconds}};
  j["model_family"] = r.model_family();
  if (r.selection) j["model_selection"] = selection_json(*r.selection);
  if (r.family) {
    j.erase("polynomials");
    write_family(j, *r.family);
  }
  return j;
}

FitRecord fit_record_from_json(const json& j, const std::string& file) {
  const Reader rd{file};
  FitRecord r;
  r.tool_version = rd.at(rd.at(j, "tool", ""), "version", "tool.").get<std::string>();
  if (j.contains("campaign")) {
    r.campaign_name = j["campaign"].value("name", "");
    r.campaign_source = j["campaign"].value("source", "");
  }
  const json& cond = rd.at(j, "conditioning", "");
  r.cutoff_hz = rd.num(cond, "cutoff_hz", "conditioning.");
  r.zero_phase = cond.value("zero_phase", true);
  r.thesis = cond.value("thesis", false);
  const json& stroke = rd.at(j, "stroke", "");
  if (stroke.is_null())
    r.stroke = {0.0, 0.0};  // several strokes
  else
    r.stroke = {rd.num(stroke, "frequency_hz", "stroke."), rd.num(stroke, "amplitude_mm", "stroke.")};
  if (j.contains("strokes") && j["strokes"].is_array()) {
    for (std::size_t i = 0; i < j["strokes"].size(); ++i) {
      const std::string where = "strokes[" + std::to_string(i) + "].";
      r.strokes.push_back({rd.num(j["strokes"][i], "frequency_hz", where),
                           rd.num(j["strokes"][i], "amplitude_mm", where)});
    }
  } else {
    r.strokes = {r.stroke};  // written before campaigns could hold several strokes
  }
  if (j.contains("model_selection")) r.selection = selection_from_json(rd, j["model_selection"]);
  // The boucwen family's record (runs with a current channel or without a
  // stroke) has its "family" block, the thesis fitter's has not.
  if (j.value("model_family", "boucwen") != "boucwen" || j.contains("family")) {
    r.family = read_family(rd, j);
    return r;
  }
  const json& runs = rd.at(j, "runs", "");
  if (!runs.is_array()) throw Error(file + ": key 'runs' is not an array");
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const std::string where = "runs[" + std::to_string(i) + "].";
    const json& jr = runs[i];
    RunFit f;
    read_run_meta(rd, jr, where, f);
    f.params.value = rd.params(rd.at(jr, "params", where), where + "params.");
    if (jr.contains("std_error"))
      f.params.std_error = rd.params(jr["std_error"], where + "std_error.");
    r.summary.runs.push_back(f);
  }
  if (j.contains("polynomials")) {
    const json& p = j["polynomials"];
    r.summary.alpha_poly.poly.coefficients = rd.nums(p["alpha"], "coefficients", "polynomials.alpha.");
    r.summary.alpha_poly.residuals = rd.nums(p["alpha"], "residuals", "polynomials.alpha.");
    r.summary.k0_poly.poly.coefficients = rd.nums(p["k0"], "coefficients", "polynomials.k0.");
    r.summary.k0_poly.residuals = rd.nums(p["k0"], "residuals", "polynomials.k0.");
  }
  const json& m = rd.at(j, "model", "");
  CurrentModel& cm = r.summary.joint.model;
  cm.shape = {rd.num(m, "gamma", "model."), rd.num(m, "beta", "model."), rd.num(m, "A", "model."),
              rd.num(m, "n", "model.")};
  cm.c0 = rd.num(m, "c0", "model.");
  cm.f0 = rd.num(m, "f0", "model.");
  cm.alpha.coefficients = rd.nums(m, "alpha_poly", "model.");
  cm.k0.coefficients = rd.nums(m, "k0_poly", "model.");
  // Absent (records of the thesis mode, or from before): shape and c0 shared.
  if (m.contains("log_A_poly")) cm.log_A.coefficients = rd.nums(m, "log_A_poly", "model.");
  if (m.contains("c0_poly")) cm.c0_poly.coefficients = rd.nums(m, "c0_poly", "model.");
  r.summary.joint.converged = m.value("converged", true);
  r.summary.joint.termination = m.value("termination", "");
  r.summary.joint.iterations = m.value("iterations", 0);
  r.summary.joint.rmse_n = m.contains("rmse_n") ? rd.num(m, "rmse_n", "model.") : NAN;
  r.summary.joint.seconds = m.value("seconds", 0.0);
  r.summary.seconds = j.value("seconds", 0.0);
  return r;
}

void write_fit_json(const std::filesystem::path& file, const FitRecord& record) {
  const json j = to_json(record);
  write_text_atomically(file, [&](std::ostream& out) { out << std::setw(2) << j << "\n"; });
}

FitRecord read_fit_json(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw Error(file.string() + ": cannot open fit record");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw Error(file.string() + ": not valid JSON (" + e.what() + ")");
  }
  try {
    return fit_record_from_json(j, file.string());
  } catch (const json::exception& e) {
    // A value of the wrong type where the reader did not check it itself.
    throw Error(file.string() + ": not a fit record mrid can read (" + e.what() + ")");
  }
}

std::optional<MotionRange> fitted_motion(const FitRecord& record) {
  const auto no_stroke = [](const Stroke& k) { return !(k.frequency_hz > 0 && k.amplitude_mm > 0); };
  if (record.family) {
    for (const auto& run : record.family->varying)
      if (!run.has_stroke) return std::nullopt;
    for (const auto& run : record.family->runs)
      if (no_stroke(run.stroke)) return std::nullopt;
  } else {
    for (const auto& run : record.summary.runs)
      if (no_stroke(run.stroke)) return std::nullopt;
  }
  std::vector<Stroke> strokes = record.strokes;
  if (strokes.empty()) strokes.push_back(record.stroke);
  MotionRange m;
  for (const Stroke& k : strokes) {
    if (no_stroke(k)) return std::nullopt;  // an older fit.json without its strokes
    m.amplitude_mm = std::max(m.amplitude_mm, k.amplitude_mm);
    m.peak_speed_mm_s = std::max(m.peak_speed_mm_s, k.peak_velocity_mm_s());
  }
  return m;
}

}  // namespace mrid
