#include "fit/fit_json.h"

#include <algorithm>
#include <array>

#include <cmath>
#include <fstream>
#include <iomanip>

#include "core/atomic_file.h"
#include "core/error.h"
#include "fit/json_reader.h"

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

// Correlations that could not be computed are null (NaN).
Identifiability identifiability_from_json(const JsonReader& rd, const json& j, const std::string& where) {
  Identifiability id;
  rd.require_object(j, where);
  id.names = rd.texts_or(j, "parameters", where);
  id.problems = rd.texts_or(j, "problems", where);
  const auto p = static_cast<Eigen::Index>(id.names.size());
  id.correlation = Eigen::MatrixXd::Constant(p, p, NAN);
  if (!rd.has(j, "correlation", where)) return id;
  const json& corr = j["correlation"];
  rd.require_array(corr, where + "correlation");
  for (std::size_t i = 0; i < corr.size(); ++i) {
    const std::vector<double> row = rd.numbers(corr[i], where + "correlation[" + std::to_string(i) + "]", true);
    for (std::size_t k = 0; k < row.size(); ++k)
      if (static_cast<Eigen::Index>(i) < p && static_cast<Eigen::Index>(k) < p)
        id.correlation(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = row[k];
  }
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

// Fitted parameters are required numbers; their standard errors are null
// when they could not be computed.
BoucWenParams params_from_json(const JsonReader& rd, const json& j, const std::string& where, bool errors) {
  const auto v = [&](const char* key) { return errors ? rd.nullable(j, key, where) : rd.num(j, key, where); };
  rd.require_object(j, where);
  return {v("gamma"), v("beta"), v("A"), v("c0"), v("k0"), v("alpha"), v("f0"), v("n")};
}

// {"frequency_hz", "amplitude_mm"}, or null: no stroke.
std::optional<Stroke> stroke_from_json(const JsonReader& rd, const json& j, const std::string& where) {
  if (j.is_null()) return std::nullopt;
  return Stroke{rd.num(j, "frequency_hz", where), rd.num(j, "amplitude_mm", where)};
}

// A fitted window's first sample and length; `where` names the span object.
template <class Fit>
void read_span(const JsonReader& rd, const json& span, const std::string& where, Fit& f) {
  f.span_first = rd.long_or(span, "first_sample", where, 0, 0);
  f.span_count = rd.long_or(span, "count", where, 0, 0);
  f.span_source = rd.text_or(span, "source", where, "");
}

template <class Fit>
void read_run_meta(const JsonReader& rd, const json& jr, const std::string& where, Fit& f) {
  f.current_a = rd.num(jr, "current_a", where);
  f.file = rd.text_or(jr, "file", where, "");
  f.rmse_n = rd.nullable(jr, "rmse_n", where);
  f.nrmse = rd.nullable(jr, "nrmse", where);
  f.r2 = rd.nullable(jr, "r2", where);
  f.converged = rd.boolean_or(jr, "converged", where, false);
  f.termination = rd.text_or(jr, "termination", where, "");
  f.iterations = rd.int_or(jr, "iterations", where, 0, 0);
  f.seconds = rd.num_or(jr, "seconds", where, 0.0);
  f.prelude_cycles = rd.int_or(jr, "prelude_cycles", where, 0, 0);
  if (rd.has(jr, "span", where)) {
    read_span(rd, jr["span"], where + "span.", f);
    f.span_cycles = rd.int_or(jr["span"], "cycles", where + "span.", 0, 0);
  }
  f.sample_rate_hz = rd.num_or(jr, "sample_rate_hz", where, 0.0);
  f.cutoff_hz = rd.num_or(jr, "cutoff_hz", where, 0.0);
  f.x_offset_mm = rd.num_or(jr, "x_offset_mm", where, 0.0);
  if (rd.has(jr, "segment", where)) f.segment = rd.int_or(jr, "segment", where, 0, 0);
  // null or absent: the record has no stroke (Stroke's default is the bench's).
  f.stroke = rd.has(jr, "stroke", where) ? stroke_from_json(rd, jr["stroke"], where + "stroke.").value_or(Stroke{0.0, 0.0})
                                         : Stroke{0.0, 0.0};
  if (rd.has(jr, "identifiability", where))
    f.identifiability = identifiability_from_json(rd, jr["identifiability"], where + "identifiability.");
  f.warnings = rd.texts_or(jr, "warnings", where);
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
  const JsonReader rd{file};
  const std::string name = rd.text(m, "family", "model.");
  const Family* f = find_family(name);
  if (!f) throw Error(file + ": model.family '" + name + "' is not a model family (" + family_names() + ")");
  FamilyJointFit j;
  j.model.family = f;
  const json& params = rd.at(m, "parameters", "model.");
  for (const ParameterSpec& spec : f->parameters()) {
    const std::string where = "model.parameters." + spec.name + ".";
    const json& p = rd.at(params, spec.name, "model.parameters.");
    j.model.coefficients.push_back(rd.nums(p, "coefficients", where));
    if (j.model.coefficients.back().empty()) rd.fail(where + "coefficients", "is empty");
    const std::string link = rd.text_or(p, "link", where, "identity");
    if (link != "log" && link != "identity") rd.fail(where + "link", "expected \"log\" or \"identity\", got \"" + link + "\"");
    j.model.log_link.push_back(link == "log");
    if (rd.has(p, "std_errors", where)) j.std_errors.push_back(rd.nullable_nums(p, "std_errors", where));
  }
  if (j.std_errors.size() != j.model.coefficients.size()) j.std_errors.clear();
  if (rd.has(m, "identifiability", "model."))
    j.identifiability = identifiability_from_json(rd, m["identifiability"], "model.identifiability.");
  if (rd.has(m, "levels", "model.")) {
    rd.require_array(m["levels"], "model.levels");
    for (std::size_t i = 0; i < m["levels"].size(); ++i) {
      const json& l = m["levels"][i];
      const std::string where = "model.levels[" + std::to_string(i) + "].";
      FamilyJointFit::Level level;
      level.current_a = rd.num(l, "current_a", where);
      // The parameters at a level and their standard errors: null when
      // they could not be computed.
      const auto value_of = [&](const char* key, const std::string& name) {
        return rd.has(l, key, where) ? rd.nullable(l[key], name, where + key + ".") : NAN;
      };
      for (const ParameterSpec& spec : f->parameters()) {
        level.value.push_back(value_of("values", spec.name));
        level.std_error.push_back(value_of("std_errors", spec.name));
      }
      j.levels.push_back(std::move(level));
    }
  }
  j.converged = rd.boolean_or(m, "converged", "model.", true);
  j.termination = rd.text_or(m, "termination", "model.", "");
  j.iterations = rd.int_or(m, "iterations", "model.", 0, 0);
  j.rmse_n = rd.nullable(m, "rmse_n", "model.");
  j.seconds = rd.num_or(m, "seconds", "model.", 0.0);
  if (rd.has(m, "current_lag", "model.")) {
    const json& lag = m["current_lag"];
    j.eta_per_s = rd.num(lag, "eta_per_s", "model.current_lag.");
    if (!(j.eta_per_s > 0)) rd.fail("model.current_lag.eta_per_s", "must be > 0");
    j.eta_std_error = rd.nullable(lag, "std_error_per_s", "model.current_lag.");
    j.eta_fixed = rd.boolean_or(lag, "fixed", "model.current_lag.", false);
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

FamilyFitSummary read_family(const JsonReader& rd, const json& j) {
  FamilyFitSummary s;
  s.joint = family_joint_from_json(rd.at(j, "model", ""), rd.file);
  s.family = s.joint.model.family;
  const json& runs = rd.at(j, "runs", "");
  rd.require_array(runs, "runs");
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const std::string where = "runs[" + std::to_string(i) + "].";
    FamilyRunFit r;
    read_run_meta(rd, runs[i], where, r);
    const json& params = rd.at(runs[i], "params", where);
    const bool errors = rd.has(runs[i], "std_error", where);
    for (const ParameterSpec& p : s.family->parameters()) {
      r.value.push_back(rd.num(params, p.name, where + "params."));
      r.std_error.push_back(errors ? rd.nullable(runs[i]["std_error"], p.name, where + "std_error.") : NAN);
    }
    s.runs.push_back(std::move(r));
  }
  if (rd.has(j, "varying_current_runs", "")) {
    const json& vr = j["varying_current_runs"];
    rd.require_array(vr, "varying_current_runs");
    for (std::size_t i = 0; i < vr.size(); ++i) {
      const std::string where = "varying_current_runs[" + std::to_string(i) + "].";
      const json& e = vr[i];
      FamilyVaryingRun v;
      v.file = rd.text(e, "file", where);
      if (rd.has(e, "segment", where)) v.segment = rd.int_or(e, "segment", where, 0, 0);
      const json& c = rd.at(e, "current", where);
      v.current_min_a = rd.num(c, "min_a", where + "current.");
      v.current_max_a = rd.num(c, "max_a", where + "current.");
      v.current_a = rd.num(c, "mean_a", where + "current.");
      if (const auto stroke = rd.has(e, "stroke", where) ? stroke_from_json(rd, e["stroke"], where + "stroke.")
                                                         : std::nullopt) {
        v.has_stroke = true;
        v.stroke = *stroke;
      }
      read_span(rd, rd.at(e, "span", where), where + "span.", v);
      v.sample_rate_hz = rd.num(e, "sample_rate_hz", where);
      v.cutoff_hz = rd.num(e, "cutoff_hz", where);
      v.x_offset_mm = rd.num_or(e, "x_offset_mm", where, 0.0);
      v.rmse_n = rd.nullable(e, "rmse_n", where);
      v.nrmse = rd.nullable(e, "nrmse", where);
      v.r2 = rd.nullable(e, "r2", where);
      v.warnings = rd.texts_or(e, "warnings", where);
      s.varying.push_back(std::move(v));
    }
  }
  s.seconds = rd.num_or(j, "seconds", "", 0.0);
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

std::map<std::string, int> degree_map(const JsonReader& rd, const json& j, const std::string& key, const std::string& where) {
  const json& m = rd.at(j, key, where);
  rd.require_object(m, where + key + ".");
  std::map<std::string, int> out;
  for (const auto& [name, v] : m.items())
    out[name] = static_cast<int>(rd.integer(v, where + key + "." + name, 0, INT_MAX));
  return out;
}

// Scores of layouts whose fit failed are null.
DegreeSearch degree_search_from_json(const JsonReader& rd, const json& j) {
  const std::string where = "model_selection.degrees.";
  DegreeSearch d;
  d.start = degree_map(rd, j, "start", where);
  d.chosen = degree_map(rd, j, "chosen", where);
  d.fixed = rd.texts_or(j, "fixed_by_user", where);
  d.note = rd.text_or(j, "note", where, "");
  d.start_coefficients = rd.int_or(j, "start_joint_coefficients", where, 0, 0);
  d.coefficients = rd.int_or(j, "joint_coefficients", where, 0, 0);
  const auto score = [&](const json& o, const char* key, const std::string& w) {
    rd.at(o, key, w);
    return rd.nullable(o, key, w);
  };
  d.start_cv_nrmse = score(j, "start_cv_nrmse_mean", where);
  d.start_cv_nrmse_worst = score(j, "start_cv_nrmse_worst", where);
  d.cv_nrmse = score(j, "cv_nrmse_mean", where);
  d.cv_nrmse_worst = score(j, "cv_nrmse_worst", where);
  d.seconds = rd.num_or(j, "seconds", where, 0.0);
  if (rd.has(j, "trials", where)) {
    rd.require_array(j["trials"], where + "trials");
    for (std::size_t i = 0; i < j["trials"].size(); ++i) {
      const json& e = j["trials"][i];
      const std::string w = where + "trials[" + std::to_string(i) + "].";
      DegreeTrial t;
      t.round = rd.int_or(e, "round", w, 0, 0);
      t.parameter = rd.text(e, "parameter", w);
      t.degree = rd.int_or(e, "degree", w, 0, 0);
      t.coefficients = rd.int_or(e, "joint_coefficients", w, 0, 0);
      t.cv_nrmse = score(e, "cv_nrmse_mean", w);
      t.cv_nrmse_worst = score(e, "cv_nrmse_worst", w);
      t.accepted = rd.boolean_or(e, "accepted", w, false);
      t.error = rd.text_or(e, "error", w, "");
      d.trials.push_back(std::move(t));
    }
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

// Scores of families whose fit failed are null.
ModelSelection selection_from_json(const JsonReader& rd, const json& j) {
  const std::string where = "model_selection.";
  ModelSelection m;
  m.method = rd.text_or(j, "method", where, "");
  m.folds = rd.int_or(j, "folds", where, 0, 0);
  m.seconds = rd.num_or(j, "seconds", where, 0.0);
  m.chosen = rd.text(j, "chosen", where);
  if (rd.has(j, "families", where)) {
    rd.require_array(j["families"], where + "families");
    for (std::size_t i = 0; i < j["families"].size(); ++i) {
      const json& f = j["families"][i];
      const std::string w = where + "families[" + std::to_string(i) + "].";
      const auto score = [&](const char* key) {
        rd.at(f, key, w);
        return rd.nullable(f, key, w);
      };
      FamilyScore s;
      s.family = rd.text(f, "family", w);
      s.parameters = rd.int_or(f, "parameters", w, 0, 0);
      s.coefficients = rd.int_or(f, "joint_coefficients", w, 0, 0);
      s.fit_rmse_n = score("fit_rmse_n");
      s.fit_nrmse = score("fit_nrmse_mean");
      s.cv_nrmse = score("cv_nrmse_mean");
      s.cv_nrmse_worst = score("cv_nrmse_worst");
      s.converged = rd.boolean_or(f, "converged", w, false);
      s.seconds = rd.num_or(f, "seconds", w, 0.0);
      s.error = rd.text_or(f, "error", w, "");
      m.scores.push_back(std::move(s));
    }
  }
  if (rd.has(j, "degrees", where)) m.degrees = degree_search_from_json(rd, j["degrees"]);  // absent in older fit.json files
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
        {"robust", r.robust ? json("huber") : json(nullptr)},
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
  const JsonReader rd{file};
  FitRecord r;
  r.tool_version = rd.text(rd.at(j, "tool", ""), "version", "tool.");
  if (rd.has(j, "campaign", "")) {
    r.campaign_name = rd.text_or(j["campaign"], "name", "campaign.", "");
    r.campaign_source = rd.text_or(j["campaign"], "source", "campaign.", "");
  }
  const json& cond = rd.at(j, "conditioning", "");
  r.cutoff_hz = rd.num(cond, "cutoff_hz", "conditioning.");
  r.zero_phase = rd.boolean_or(cond, "zero_phase", "conditioning.", true);
  r.thesis = rd.boolean_or(cond, "thesis", "conditioning.", false);
  r.robust = cond.contains("robust") && !cond["robust"].is_null();
  // null: several strokes.
  r.stroke = stroke_from_json(rd, rd.at(j, "stroke", ""), "stroke.").value_or(Stroke{0.0, 0.0});
  if (rd.has(j, "strokes", "")) {
    rd.require_array(j["strokes"], "strokes");
    for (std::size_t i = 0; i < j["strokes"].size(); ++i) {
      const std::string where = "strokes[" + std::to_string(i) + "].";
      r.strokes.push_back({rd.num(j["strokes"][i], "frequency_hz", where),
                           rd.num(j["strokes"][i], "amplitude_mm", where)});
    }
  } else {
    r.strokes = {r.stroke};  // written before campaigns could hold several strokes
  }
  if (rd.has(j, "model_selection", "")) r.selection = selection_from_json(rd, j["model_selection"]);
  // The boucwen family's record (runs with a current channel or without a
  // stroke) has its "family" block, the thesis fitter's has not.
  if (rd.text_or(j, "model_family", "", "boucwen") != "boucwen" || j.contains("family")) {
    r.family = read_family(rd, j);
    return r;
  }
  const json& runs = rd.at(j, "runs", "");
  rd.require_array(runs, "runs");
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const std::string where = "runs[" + std::to_string(i) + "].";
    const json& jr = runs[i];
    RunFit f;
    read_run_meta(rd, jr, where, f);
    f.params.value = params_from_json(rd, rd.at(jr, "params", where), where + "params.", false);
    if (rd.has(jr, "std_error", where))
      f.params.std_error = params_from_json(rd, jr["std_error"], where + "std_error.", true);
    r.summary.runs.push_back(f);
  }
  if (rd.has(j, "polynomials", "")) {
    const json& p = j["polynomials"];
    const json& alpha = rd.at(p, "alpha", "polynomials.");
    const json& k0 = rd.at(p, "k0", "polynomials.");
    r.summary.alpha_poly.poly.coefficients = rd.nums(alpha, "coefficients", "polynomials.alpha.");
    r.summary.alpha_poly.residuals = rd.nums(alpha, "residuals", "polynomials.alpha.");
    r.summary.k0_poly.poly.coefficients = rd.nums(k0, "coefficients", "polynomials.k0.");
    r.summary.k0_poly.residuals = rd.nums(k0, "residuals", "polynomials.k0.");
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
  if (rd.has(m, "log_A_poly", "model.")) cm.log_A.coefficients = rd.nums(m, "log_A_poly", "model.");
  if (rd.has(m, "c0_poly", "model.")) cm.c0_poly.coefficients = rd.nums(m, "c0_poly", "model.");
  r.summary.joint.converged = rd.boolean_or(m, "converged", "model.", true);
  r.summary.joint.termination = rd.text_or(m, "termination", "model.", "");
  r.summary.joint.iterations = rd.int_or(m, "iterations", "model.", 0, 0);
  r.summary.joint.rmse_n = rd.nullable(m, "rmse_n", "model.");
  r.summary.joint.seconds = rd.num_or(m, "seconds", "model.", 0.0);
  r.summary.seconds = rd.num_or(j, "seconds", "", 0.0);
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
  } catch (const json::exception& e) {  // a syntax error, or a number beyond the double range (1e999)
    throw Error(file.string() + ": not valid JSON (" + e.what() + ")");
  }
  try {
    return fit_record_from_json(j, file.string());
  } catch (const json::exception& e) {
    // A value of the wrong type where the reader did not check it itself.
    throw Error(file.string() + ": not a fit record mrid can read (" + e.what() + ")");
  }
}

namespace {

// "0.2.1" → {0, 2, 1}; a suffix ("0.2.1-dev") is dropped.
std::optional<std::array<long, 3>> version_numbers(const std::string& text) {
  std::array<long, 3> v{};
  std::size_t at = 0;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const std::size_t end = text.find_first_not_of("0123456789", at);
    const std::size_t stop = end == std::string::npos ? text.size() : end;
    if (stop == at || stop - at > 9) return std::nullopt;
    v[k] = std::stol(text.substr(at, stop - at));
    if (k + 1 < v.size()) {
      if (stop >= text.size() || text[stop] != '.') return std::nullopt;
      at = stop + 1;
    }
  }
  return v;
}

}  // namespace

std::optional<std::string> newer_writer_warning(const FitRecord& record, const std::string& file,
                                                const std::string& this_version) {
  const auto written = version_numbers(record.tool_version), here = version_numbers(this_version);
  if (!written || !here || *written <= *here) return std::nullopt;
  return file + " was written by mrid " + record.tool_version + ", newer than this mrid " + this_version +
         ": what that version added to fit.json is ignored here and what it changed may be misread; "
         "read it with mrid " + record.tool_version + " or later";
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
