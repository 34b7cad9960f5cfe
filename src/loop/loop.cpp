#include "loop/loop.h"

#include <cmath>
#include <fstream>
#include <limits>

#include "core/atomic_file.h"
#include "core/error.h"
#include "damper/damper.h"
#include "io/csv.h"
#include "tables/lookup.h"

namespace mrid {

namespace {

double step_s(const LoopOptions& o) { return 1.0 / (o.controller_rate_hz * o.substeps); }

// simulate_loop's errors (a diverging seat reaches Damper::step's check of
// finite inputs) with the run they come from.
LoopSeries simulate_named(PlantDamper& plant, const ControllerSpec& c, const ExcitationSpec& e,
                          const TableSet& tables, const BaseMotion& base, const LoopOptions& o) {
  try {
    return simulate_loop(plant, c, tables, base, o);
  } catch (const Error& err) {
    const std::string what = err.what();
    const bool diverged = what.find("finite") != std::string::npos;
    throw Error("controller '" + c.name + "' under excitation '" + e.name + "': " + what +
                (diverged ? " (the seat's motion diverged: the integration step is too coarse for this seat and "
                            "damper; raise --substeps)"
                          : ""));
  }
}

// Every controller under one excitation, the base motion made once for all
// of them (a sweep: once per frequency).
std::vector<LoopRun> run_excitation(PlantDamper& plant, const std::vector<ControllerSpec>& controllers,
                                    const ExcitationSpec& e, const TableSet& tables, const LoopOptions& o) {
  std::vector<LoopRun> runs;
  for (const ControllerSpec& c : controllers) runs.push_back({c.name, e.name, {}, {}, {}});
  const double h = step_s(o);
  if (e.kind != ExcitationKind::sweep) {
    const BaseMotion base = base_motion(e, h);
    const double f = e.kind == ExcitationKind::harmonic ? e.frequency_hz : 0.0;
    for (std::size_t c = 0; c < controllers.size(); ++c) {
      runs[c].series = simulate_named(plant, controllers[c], e, tables, base, o);
      runs[c].metrics = loop_metrics(runs[c].series, e.settle_s, f);
    }
    return runs;
  }
  for (const double f : sweep_frequencies(e)) {
    const BaseMotion base = base_motion(e, h, f);
    const double base_g = std::pow(2.0 * M_PI * f, 2) * harmonic_amplitude_mm(e, f) / kStandardGravity;
    for (std::size_t c = 0; c < controllers.size(); ++c) {
      TransmissibilityPoint p;
      p.frequency_hz = f;
      runs[c].series = simulate_named(plant, controllers[c], e, tables, base, o);
      p.metrics = loop_metrics(runs[c].series, e.settle_s, f);
      p.transmissibility = p.metrics.accel_at_frequency_g / base_g;
      runs[c].sweep.push_back(p);
      runs[c].metrics = p.metrics;
    }
  }
  return runs;
}

CurrentRange damper_range(const Damper& d) { return {d.current_min_a(), d.current_max_a()}; }

}  // namespace

const LoopRun* ClosedLoopSummary::find(const std::string& controller, const std::string& excitation) const {
  for (const LoopRun& r : runs)
    if (r.controller == controller && r.excitation == excitation) return &r;
  return nullptr;
}

ClosedLoopSummary run_closed_loop(Damper& damper, const TableSet& tables, const ClosedLoopOptions& options) {
  ClosedLoopSummary s;
  LoopOptions o = options.loop;
  if (!options.current_range_given) o.current = damper_range(damper);
  if (!(o.current.max_a > o.current.min_a))
    throw Error("closed loop: the current range " + std::to_string(o.current.min_a) + " … " +
                std::to_string(o.current.max_a) + " A is empty (a fit at one current; give --current-range)");
  s.family = damper.family();
  s.current = o.current;
  s.seat = o.seat;
  s.controller_rate_hz = o.controller_rate_hz;
  s.step_s = step_s(o);
  s.controllers = options.controllers;
  for (const ExcitationSpec& e : options.excitations) s.excitations.push_back(with_default_timing(e));
  for (const ControllerSpec& c : s.controllers)
    if (c.kind == ControllerKind::clipped_optimal) {
      s.lqr_gain = lqr_gain(seat_lqr_a(o.seat), seat_lqr_b(o.seat), c.lqr_q, c.lqr_r);
      break;
    }
  IdentifiedDamper model(damper);
  TableDamper table(tables);
  PlantDamper& plant = options.table_plant ? static_cast<PlantDamper&>(table) : model;
  s.plant = options.table_plant ? "tables" : "model";
  std::vector<std::vector<LoopRun>> by_excitation;
  for (const ExcitationSpec& e : s.excitations)
    by_excitation.push_back(run_excitation(plant, s.controllers, e, tables, o));
  for (std::size_t c = 0; c < s.controllers.size(); ++c)
    for (auto& runs : by_excitation) s.runs.push_back(std::move(runs[c]));
  return s;
}

std::string file_stem(const std::string& name) {
  std::string out;
  for (char ch : name) {
    const bool keep = std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '.';
    out += keep ? ch : '_';
  }
  return out;
}

namespace {

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json metrics_json(const LoopMetrics& m) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, value] : metric_values(m)) j[name] = number_or_null(value);
  return j;
}

nlohmann::json excitation_json(const ExcitationSpec& e) {
  static const char* kinds[] = {"harmonic", "step", "random", "record", "sweep"};
  nlohmann::json j{{"name", e.name}, {"kind", kinds[static_cast<int>(e.kind)]}, {"duration_s", e.duration_s},
                   {"settle_s", e.settle_s}};
  switch (e.kind) {
    case ExcitationKind::harmonic:
      j["frequency_hz"] = e.frequency_hz;
      j["amplitude_mm"] = harmonic_amplitude_mm(e, e.frequency_hz);
      break;
    case ExcitationKind::step:
      j["step_mm"] = e.step_mm;
      j["at_s"] = e.step_at_s;
      j["rise_s"] = e.rise_s;
      break;
    case ExcitationKind::random:
      j["psd_frequency_hz"] = e.psd_frequency_hz;
      j["psd_m2_s4_hz"] = e.psd_m2_s4_hz;
      j["seed"] = e.seed;
      break;
    case ExcitationKind::record:
      j["file"] = e.file.string();
      j["column"] = e.value_column;
      break;
    case ExcitationKind::sweep:
      j["f0_hz"] = e.sweep_f0_hz;
      j["f1_hz"] = e.sweep_f1_hz;
      j["points"] = e.sweep_points;
      if (e.amplitude_mm > 0.0) j["amplitude_mm"] = e.amplitude_mm;
      else j["accel_g"] = e.accel_g;
      break;
  }
  return j;
}

nlohmann::json controller_json(const ControllerSpec& c) {
  static const char* kinds[] = {"constant", "skyhook-onoff", "skyhook", "groundhook", "clipped-optimal", "fuzzy"};
  nlohmann::json j{{"name", c.name}, {"kind", kinds[static_cast<int>(c.kind)]}};
  if (c.kind == ControllerKind::skyhook) j["alpha"] = c.skyhook_alpha;
  if (c.kind == ControllerKind::clipped_optimal) {
    j["q"] = {{c.lqr_q(0, 0), c.lqr_q(0, 1)}, {c.lqr_q(1, 0), c.lqr_q(1, 1)}};
    j["r"] = c.lqr_r;
  }
  if (c.kind == ControllerKind::fuzzy) {
    j["velocity_scale_mm_s"] = c.fuzzy_velocity_scale_mm_s;
    j["max_current_a"] = c.fuzzy_max_current_a;
  }
  return j;
}

void write_series(const std::filesystem::path& file, const LoopSeries& s) {
  const auto col = [](const std::vector<double>& v) { return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())).eval(); };
  write_csv(file, {"t_s", "y_mm", "x_mm", "xd_mm_s", "xdd_mm_s2", "aw_m_s2", "demanded_n", "delivered_n", "current_a"},
            {col(s.t_s), col(s.y_mm), col(s.x_mm), col(s.v_mm_s), col(s.a_mm_s2), col(s.aw_m_s2), col(s.demanded_n),
             col(s.delivered_n), col(s.current_a)},
            12);
}

}  // namespace

nlohmann::json loop_json(const ClosedLoopSummary& s, const nlohmann::json& provenance,
                         const std::vector<MetricChange>& changes) {
  nlohmann::json j;
  j["format"] = "mrid-loop-1";
  j["provenance"] = provenance;
  j["family"] = s.family;
  j["plant"] = s.plant;
  j["seat"] = {{"mass_kg", s.seat.mass_kg}, {"stiffness_n_mm", s.seat.stiffness_n_mm}};
  j["controller_rate_hz"] = s.controller_rate_hz;
  j["step_s"] = s.step_s;
  j["current_a"] = {s.current.min_a, s.current.max_a};
  j["lqr_gain"] = {s.lqr_gain[0], s.lqr_gain[1]};
  for (const ExcitationSpec& e : s.excitations) j["excitations"].push_back(excitation_json(e));
  for (const ControllerSpec& c : s.controllers) j["controllers"].push_back(controller_json(c));
  for (const LoopRun& r : s.runs) {
    nlohmann::json run{{"controller", r.controller}, {"excitation", r.excitation}, {"metrics", metrics_json(r.metrics)}};
    for (const TransmissibilityPoint& p : r.sweep)
      run["transmissibility"].push_back({{"frequency_hz", p.frequency_hz}, {"transmissibility", p.transmissibility},
                                         {"metrics", metrics_json(p.metrics)}});
    run["series_csv"] = "loop_" + file_stem(r.controller) + "_" + file_stem(r.excitation) + ".csv";
    j["runs"].push_back(run);
  }
  for (const MetricChange& c : changes)
    j["compare"].push_back({{"controller", c.controller}, {"excitation", c.excitation}, {"metric", c.metric},
                            {"old", c.old_value}, {"new", c.new_value}, {"percent", number_or_null(c.percent)}});
  return j;
}

void write_loop_outputs(const std::filesystem::path& dir, const ClosedLoopSummary& s,
                        const nlohmann::json& provenance, const std::vector<MetricChange>& changes) {
  std::filesystem::create_directories(dir);
  for (const LoopRun& r : s.runs) {
    const std::string stem = file_stem(r.controller) + "_" + file_stem(r.excitation);
    write_series(dir / ("loop_" + stem + ".csv"), r.series);
    if (r.sweep.empty()) continue;
    Eigen::VectorXd f(static_cast<Eigen::Index>(r.sweep.size())), T(f.size());
    for (std::size_t k = 0; k < r.sweep.size(); ++k)
      f[static_cast<Eigen::Index>(k)] = r.sweep[k].frequency_hz, T[static_cast<Eigen::Index>(k)] = r.sweep[k].transmissibility;
    write_csv(dir / ("transmissibility_" + stem + ".csv"), {"frequency_hz", "transmissibility"}, {f, T});
  }
  const std::string text = loop_json(s, provenance, changes).dump(2) + "\n";
  write_text_atomically(dir / "loop.json", [&](std::ostream& out) { out << text; });
}

std::vector<MetricChange> compare_loop(const nlohmann::json& old_loop, const nlohmann::json& now,
                                       const std::string& old_file) {
  if (!old_loop.contains("runs") || !old_loop["runs"].is_array())
    throw Error(old_file + ": not a loop.json (no 'runs' array)");
  std::vector<MetricChange> changes;
  for (const auto& run : now.at("runs")) {
    const std::string c = run.at("controller"), e = run.at("excitation");
    const nlohmann::json* old_run = nullptr;
    for (const auto& o : old_loop["runs"])
      if (o.is_object() && o.value("controller", "") == c && o.value("excitation", "") == e) old_run = &o;
    if (!old_run || !old_run->contains("metrics") || !(*old_run)["metrics"].is_object()) continue;
    for (const auto& [name, value] : run.at("metrics").items()) {
      const nlohmann::json& old_metrics = (*old_run)["metrics"];
      if (!value.is_number() || !old_metrics.contains(name) || !old_metrics[name].is_number()) continue;
      MetricChange m{c, e, name, old_metrics[name].get<double>(), value.get<double>(), 0.0};
      const double d = m.new_value - m.old_value;
      m.percent = m.old_value != 0.0 ? 100.0 * d / std::abs(m.old_value)
                  : d == 0.0        ? 0.0
                                    : std::numeric_limits<double>::infinity();
      changes.push_back(m);
    }
  }
  return changes;
}

}  // namespace mrid
