#include "io/manifest.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <optional>
#include <set>
#include <string_view>
#include <vector>

#include "core/error.h"
#include "core/number_text.h"
#include "io/tomlpp.h"

namespace mrid {
namespace {

// Messages look like "campaign.toml:12: key 'run[3].file': file 'x.csv' does
// not exist". Runs are numbered from 1 in the order of their [[run]] blocks.
struct Context {
  std::filesystem::path file;
  std::vector<std::string>* warnings;
  bool lenient = false;  // unknown keys are warnings instead of errors
};

std::string prefix(const Context& ctx, const toml::node* node) {
  std::string out = ctx.file.string();
  if (node && node->source().begin.line > 0) out += ":" + std::to_string(node->source().begin.line);
  return out;
}

[[noreturn]] void fail(const Context& ctx, const toml::node* node, const std::string& key,
                       const std::string& why) {
  throw Error(prefix(ctx, node) + ": key '" + key + "': " + why);
}

std::string type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    default: return "a date/time";
  }
}

std::string joined_key(const std::string& parent, std::string_view name) {
  return parent.empty() ? std::string(name) : parent + "." + std::string(name);
}

// Edits (insertions, deletions, substitutions, swaps of neighbours) between two keys.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] != b[j - 1])});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

// The known key `key` is most likely a misspelling of, if any: one edit
// for a short key (a "date" is not a misspelt "name"), else two, or a
// quarter of the key's length ("force_n_per_v").
std::optional<std::string> near_miss(std::string_view key, const std::set<std::string, std::less<>>& known) {
  std::optional<std::string> best;
  std::size_t best_distance = (key.size() < 5 ? 1 : std::max<std::size_t>(2, key.size() / 4)) + 1;
  for (const std::string& k : known)
    if (const std::size_t d = edit_distance(key, k); d < best_distance) best = k, best_distance = d;
  return best;
}

// A key mrid does not know is an error: a misspelt key ("segmnet",
// "[calibraton]") would otherwise be ignored and the run fitted with the
// default it was meant to override, a wrong fit that exits 0. The message
// names the near miss of a known key, if any. Lenient reading (--lenient)
// makes them warnings again, for manifests that carry notes of their own.
void check_unknown_keys(const Context& ctx, const toml::table& table, const std::string& parent,
                       const std::set<std::string, std::less<>>& known) {
  for (auto&& [key, node] : table) {
    if (known.count(key.str())) continue;
    std::string where = ctx.file.string();
    if (key.source().begin.line > 0) where.append(":").append(std::to_string(key.source().begin.line));
    const std::string name = joined_key(parent, key.str());
    const auto meant = near_miss(key.str(), known);
    const std::string hint = meant ? " — did you mean '" + joined_key(parent, *meant) + "'?" : std::string();
    if (!ctx.lenient)
      throw Error(where + ": unknown key '" + name + "'" + hint +
                  " (see the campaign.toml reference; --lenient ignores unknown keys with a warning)");
    ctx.warnings->push_back(where + ": unknown key '" + name + "' (ignored)" + hint);
  }
}

const toml::table* section(const Context& ctx, const toml::table& root, std::string_view name) {
  const toml::node* node = root.get(name);
  if (!node) return nullptr;
  if (!node->is_table())
    fail(ctx, node, std::string(name),
         "expected a table ([" + std::string(name) + "]), got " + type_name(*node));
  return node->as_table();
}

std::optional<double> number(const Context& ctx, const toml::table& table, std::string_view name,
                             const std::string& key) {
  const toml::node* node = table.get(name);
  if (!node) return std::nullopt;
  if (const auto* i = node->as_integer()) return static_cast<double>(i->get());
  if (const auto* f = node->as_floating_point()) {
    if (!std::isfinite(f->get())) fail(ctx, node, key, "must be finite, got " + general_text(f->get()));
    return f->get();
  }
  fail(ctx, node, key, "expected a number, got " + type_name(*node));
}

std::optional<std::int64_t> integer(const Context& ctx, const toml::table& table,
                                    std::string_view name, const std::string& key) {
  const toml::node* node = table.get(name);
  if (!node) return std::nullopt;
  if (const auto* i = node->as_integer()) return i->get();
  fail(ctx, node, key, "expected an integer, got " + type_name(*node));
}

std::optional<bool> boolean(const Context& ctx, const toml::table& table, std::string_view name,
                            const std::string& key) {
  const toml::node* node = table.get(name);
  if (!node) return std::nullopt;
  if (const auto* b = node->as_boolean()) return b->get();
  fail(ctx, node, key, "expected true or false, got " + type_name(*node));
}

std::optional<std::string> text(const Context& ctx, const toml::table& table, std::string_view name,
                                const std::string& key) {
  const toml::node* node = table.get(name);
  if (!node) return std::nullopt;
  const auto* s = node->as_string();
  if (!s) fail(ctx, node, key, "expected a string, got " + type_name(*node));
  if (s->get().empty()) fail(ctx, node, key, "must not be empty");
  return s->get();
}

// Checks a present value; `rule` describes the allowed range ("must be > 0").
template <typename T, typename Predicate>
void check(const Context& ctx, const toml::table& table, std::string_view name,
           const std::string& key, const std::optional<T>& value, Predicate ok,
           const std::string& rule) {
  if (value && !ok(*value))
    fail(ctx, table.get(name), key, rule + ", got " + general_text(static_cast<double>(*value)));
}

std::optional<double> positive(const Context& ctx, const toml::table& table, std::string_view name,
                               const std::string& key) {
  auto value = number(ctx, table, name, key);
  check(ctx, table, name, key, value, [](double v) { return v > 0; }, "must be > 0");
  return value;
}

void read_top_level(const Context& ctx, const toml::table& root, Manifest& m) {
  check_unknown_keys(ctx, root, "",
                    {"sample_rate_hz", "name", "calibration", "columns", "csv", "stroke", "filter",
                     "span", "fit", "model", "run", "file"});
  m.sample_rate_hz = positive(ctx, root, "sample_rate_hz", "sample_rate_hz");
  m.name = text(ctx, root, "name", "name");
}

void read_calibration(const Context& ctx, const toml::table& root, Manifest& m) {
  const toml::table* t = section(ctx, root, "calibration");
  if (!t) return;
  check_unknown_keys(ctx, *t, "calibration",
                    {"displacement_mm_per_volt", "force_n_per_volt", "current_a_per_volt"});
  // A negative factor is a legitimate sign flip (load cell mounted the other
  // way round); zero would erase the channel.
  const auto nonzero = [](double v) { return v != 0.0; };
  const auto d = number(ctx, *t, "displacement_mm_per_volt", "calibration.displacement_mm_per_volt");
  check(ctx, *t, "displacement_mm_per_volt", "calibration.displacement_mm_per_volt", d, nonzero,
        "must not be 0");
  const auto f = number(ctx, *t, "force_n_per_volt", "calibration.force_n_per_volt");
  check(ctx, *t, "force_n_per_volt", "calibration.force_n_per_volt", f, nonzero, "must not be 0");
  if (d) m.displacement_mm_per_volt = *d;
  if (f) m.force_n_per_volt = *f;
  const auto i = number(ctx, *t, "current_a_per_volt", "calibration.current_a_per_volt");
  check(ctx, *t, "current_a_per_volt", "calibration.current_a_per_volt", i,
        [](double v) { return v > 0.0; }, "must be > 0 (A per volt of the current channel)");
  if (i) m.current_a_per_volt = *i;
}

// Two of a run's columns naming one header column would read it twice (or as
// number and text at once). `t` is the table being read ([columns] or a run's
// `columns`), named `prefix`; a clash is blamed on a key set in `t`.
void check_distinct_columns(const Context& ctx, const toml::table& t, const std::string& prefix,
                            const RunColumns& c) {
  const std::pair<const char*, const std::string*> named[] = {
      {"displacement", &c.displacement}, {"force", &c.force},
      {"time", c.time ? &*c.time : nullptr}, {"events", c.events ? &*c.events : nullptr},
      {"current", c.current ? &*c.current : nullptr}};
  const auto key_of = [&](const char* name) {
    return (t.contains(name) ? prefix : std::string("columns")) + "." + name;
  };
  for (size_t b = 1; b < std::size(named); ++b) {
    for (size_t a = 0; a < b; ++a) {
      if (!named[a].second || !named[b].second || *named[a].second != *named[b].second) continue;
      const char* blamed = t.contains(named[b].first) ? named[b].first : named[a].first;
      const char* other = blamed == named[b].first ? named[a].first : named[b].first;
      fail(ctx, t.get(blamed), key_of(blamed),
           "names the same column as " + key_of(other) + " ('" + *named[b].second + "')");
    }
  }
}

// displacement/force/time/events/current from `t` over `base`.
RunColumns read_column_names(const Context& ctx, const toml::table& t, const std::string& prefix,
                             RunColumns base) {
  check_unknown_keys(ctx, t, prefix, {"displacement", "force", "time", "events", "current"});
  if (auto d = text(ctx, t, "displacement", prefix + ".displacement")) base.displacement = *d;
  if (auto f = text(ctx, t, "force", prefix + ".force")) base.force = *f;
  if (auto time = text(ctx, t, "time", prefix + ".time")) base.time = time;
  if (auto events = text(ctx, t, "events", prefix + ".events")) base.events = events;
  if (auto current = text(ctx, t, "current", prefix + ".current")) base.current = current;
  check_distinct_columns(ctx, t, prefix, base);
  return base;
}

RunColumns top_level_columns(const Manifest& m) {
  return {m.displacement_column, m.force_column, m.time_column, m.events_column, m.current_column};
}

void read_columns(const Context& ctx, const toml::table& root, Manifest& m) {
  const toml::table* t = section(ctx, root, "columns");
  if (!t) return;
  const RunColumns c = read_column_names(ctx, *t, "columns", top_level_columns(m));
  m.displacement_column = c.displacement;
  m.force_column = c.force;
  m.time_column = c.time;
  m.events_column = c.events;
  m.current_column = c.current;
}

void read_csv_section(const Context& ctx, const toml::table& root, Manifest& m) {
  const toml::table* t = section(ctx, root, "csv");
  if (!t) return;
  check_unknown_keys(ctx, *t, "csv", {"header_row"});
  const auto row = integer(ctx, *t, "header_row", "csv.header_row");
  check(ctx, *t, "header_row", "csv.header_row", row,
        [](auto v) { return v >= 1 && v <= 1000000000; }, "must be a file line number >= 1");
  if (row) m.csv_header_row = static_cast<long>(*row);
}

void read_stroke(const Context& ctx, const toml::table& root, Manifest& m) {
  const toml::table* t = section(ctx, root, "stroke");
  if (!t) return;
  check_unknown_keys(ctx, *t, "stroke", {"frequency_hz", "amplitude_mm"});
  m.stroke_frequency_hz = positive(ctx, *t, "frequency_hz", "stroke.frequency_hz");
  m.stroke_amplitude_mm = positive(ctx, *t, "amplitude_mm", "stroke.amplitude_mm");
}

void read_filter(const Context& ctx, const toml::table& root, Manifest& m) {
  const toml::table* t = section(ctx, root, "filter");
  if (!t) return;
  check_unknown_keys(ctx, *t, "filter", {"cutoff_hz", "zero_phase"});
  m.filter.cutoff_hz = positive(ctx, *t, "cutoff_hz", "filter.cutoff_hz");
  m.filter.zero_phase = boolean(ctx, *t, "zero_phase", "filter.zero_phase");
  if (m.filter.cutoff_hz && m.sample_rate_hz && *m.filter.cutoff_hz >= *m.sample_rate_hz / 2)
    fail(ctx, t->get("cutoff_hz"), "filter.cutoff_hz",
         "must be below half the sample rate (" + general_text(*m.sample_rate_hz / 2) + " Hz), got " +
             general_text(*m.filter.cutoff_hz));
}

void read_span(const Context& ctx, const toml::table& root, Manifest& m) {
  const toml::table* t = section(ctx, root, "span");
  if (!t) return;
  check_unknown_keys(ctx, *t, "span", {"first_sample", "last_sample", "cycles", "skip_cycles"});
  const auto first = integer(ctx, *t, "first_sample", "span.first_sample");
  check(ctx, *t, "first_sample", "span.first_sample", first, [](auto v) { return v >= 0; },
        "must be >= 0");
  const auto last = integer(ctx, *t, "last_sample", "span.last_sample");
  check(ctx, *t, "last_sample", "span.last_sample", last,
        [&](auto v) { return v > first.value_or(0); },
        "must be > span.first_sample (" + std::to_string(first.value_or(0)) + ")");
  const auto cycles = integer(ctx, *t, "cycles", "span.cycles");
  check(ctx, *t, "cycles", "span.cycles", cycles, [](auto v) { return v >= 1 && v <= 1000000; },
        "must be a whole number of cycles >= 1");
  const auto skip = number(ctx, *t, "skip_cycles", "span.skip_cycles");
  check(ctx, *t, "skip_cycles", "span.skip_cycles", skip, [](double v) { return v >= 0; },
        "must be >= 0");
  if (first) m.span.first_sample = static_cast<long>(*first);
  if (last) m.span.last_sample = static_cast<long>(*last);
  if (cycles) m.span.cycles = static_cast<int>(*cycles);
  m.span.skip_cycles = skip;
}

const std::set<std::string, std::less<>> kFitParameters = {"gamma", "beta", "A",     "c0",
                                                           "k0",    "alpha", "f0", "n"};

// Names of another family's parameters are checked against the family when
// the campaign is fitted (the model stage knows them; io/ does not).
bool thesis_model(const FitSettings& s) { return !s.model || *s.model == "boucwen"; }

std::map<std::string, double> read_parameter_table(const Context& ctx, const toml::table& fit,
                                                   std::string_view name, bool thesis_names) {
  std::map<std::string, double> values;
  const std::string key = "fit." + std::string(name);
  const toml::node* node = fit.get(name);
  if (!node) return values;
  if (!node->is_table())
    fail(ctx, node, key, "expected a table ([" + key + "]), got " + type_name(*node));
  for (auto&& [param, value] : *node->as_table()) {
    const std::string param_key = key + "." + std::string(param.str());
    if (thesis_names && !kFitParameters.count(param.str()))
      fail(ctx, &value, param_key,
           "unknown parameter; expected one of gamma, beta, A, c0, k0, alpha, f0, n");
    values[std::string(param.str())] = *number(ctx, *node->as_table(), param.str(), param_key);
  }
  return values;
}

void check_bounds(const Context& ctx, const toml::table& fit, const FitSettings& s) {
  const toml::table* upper_table = fit.get_as<toml::table>("upper");
  const toml::table* start_table = fit.get_as<toml::table>("start");
  for (const auto& [param, lo] : s.lower) {
    if (const auto up = s.upper.find(param); up != s.upper.end() && !(lo < up->second))
      fail(ctx, upper_table->get(param), "fit.upper." + param,
           "must be greater than fit.lower." + param + " (" + general_text(lo) + "), got " +
               general_text(up->second));
  }
  for (const auto& [param, start] : s.start) {
    const auto lo = s.lower.find(param);
    const auto up = s.upper.find(param);
    if ((lo != s.lower.end() && start < lo->second) || (up != s.upper.end() && start > up->second))
      fail(ctx, start_table->get(param), "fit.start." + param,
           "start value " + general_text(start) + " lies outside its bounds");
  }
}

void read_fit(const Context& ctx, const toml::table& root, Manifest& m) {
  const toml::table* t = section(ctx, root, "fit");
  if (!t) return;
  check_unknown_keys(ctx, *t, "fit",
                    {"free_n", "robust", "multistart", "max_iterations", "start", "lower", "upper"});
  m.fit.free_n = boolean(ctx, *t, "free_n", "fit.free_n");
  m.fit.robust = boolean(ctx, *t, "robust", "fit.robust");
  const auto multistart = integer(ctx, *t, "multistart", "fit.multistart");
  check(ctx, *t, "multistart", "fit.multistart", multistart,
        [](auto v) { return v >= 1 && v <= 100000; }, "must be between 1 and 100000");
  const auto iterations = integer(ctx, *t, "max_iterations", "fit.max_iterations");
  check(ctx, *t, "max_iterations", "fit.max_iterations", iterations,
        [](auto v) { return v >= 1 && v <= 100000000; }, "must be >= 1");
  if (multistart) m.fit.multistart = static_cast<int>(*multistart);
  if (iterations) m.fit.max_iterations = static_cast<int>(*iterations);
  const bool thesis_names = thesis_model(m.fit);
  m.fit.start = read_parameter_table(ctx, *t, "start", thesis_names);
  m.fit.lower = read_parameter_table(ctx, *t, "lower", thesis_names);
  m.fit.upper = read_parameter_table(ctx, *t, "upper", thesis_names);
  check_bounds(ctx, *t, m.fit);
}

void read_model(const Context& ctx, const toml::table& root, Manifest& m) {
  const toml::table* t = section(ctx, root, "model");
  if (!t) return;
  check_unknown_keys(ctx, *t, "model", {"family", "degrees", "current_lag_hz"});
  m.fit.model = text(ctx, *t, "family", "model.family");
  m.fit.current_lag_hz = positive(ctx, *t, "current_lag_hz", "model.current_lag_hz");
  const toml::node* node = t->get("degrees");
  if (!node) return;
  if (!node->is_table()) fail(ctx, node, "model.degrees", "expected a table ([model.degrees]), got " + type_name(*node));
  for (auto&& [param, value] : *node->as_table()) {
    const std::string key = "model.degrees." + std::string(param.str());
    const auto d = integer(ctx, *node->as_table(), param.str(), key);
    check(ctx, *node->as_table(), param.str(), key, d, [](auto v) { return v >= 0 && v <= 6; },
          "must be between 0 and 6");
    m.fit.degrees[std::string(param.str())] = static_cast<int>(*d);
  }
}

std::filesystem::path resolve_run_file(const Context& ctx, const toml::table& run,
                                       const std::string& key) {
  const auto name = text(ctx, run, "file", key);
  if (!name) fail(ctx, &run, key, "missing (each [[run]] needs file = \"…\")");
  std::filesystem::path path(*name);
  if (path.is_relative()) {
    const auto folder = ctx.file.parent_path();
    path = (folder.empty() ? std::filesystem::path(".") : folder) / path;
  }
  path = std::filesystem::absolute(path).lexically_normal();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    fail(ctx, run.get("file"), key,
         "file '" + *name + "' does not exist (looked for " + path.string() + ")");
  return path;
}

// `columns = { displacement = "CHANNEL1", … }`: per-run names, e.g. for a
// campaign whose files wire the channels differently.
RunColumns read_run_columns(const Context& ctx, const toml::table& run, const std::string& key,
                            const Manifest& m) {
  const toml::node* node = run.get("columns");
  if (!node) return top_level_columns(m);
  if (!node->is_table())
    fail(ctx, node, key + ".columns",
         "expected a table (columns = { displacement = \"…\", force = \"…\" }), got " +
             type_name(*node));
  return read_column_names(ctx, *node->as_table(), key + ".columns", top_level_columns(m));
}

std::optional<int> read_segment(const Context& ctx, const toml::table& run, const std::string& key,
                                const RunColumns& columns) {
  const auto segment = integer(ctx, run, "segment", key + ".segment");
  check(ctx, run, "segment", key + ".segment", segment,
        [](auto v) { return v >= 0 && v <= 1000000; }, "must be an acquisition number >= 0");
  if (segment && !columns.events)
    fail(ctx, run.get("segment"), key + ".segment",
         "needs [columns] events = \"…\" (the text column of DAQ Pause/Resume events the file "
         "is split at)");
  if (!segment) return std::nullopt;
  return static_cast<int>(*segment);
}

// window_s = [t0, t1]: seconds from the run's first sample, kept for the
// conditioning stage (which checks it against the run's length).
std::optional<std::array<double, 2>> read_window(const Context& ctx, const toml::table& run,
                                                 const std::string& key) {
  const std::string k = key + ".window_s";
  const toml::node* node = run.get("window_s");
  if (!node) return std::nullopt;
  const toml::array* array = node->as_array();
  if (!array || array->size() != 2)
    fail(ctx, node, k,
         "expected [t0, t1] (seconds from the run's first sample), got " +
             (array ? "an array of " + std::to_string(array->size()) : type_name(*node)));
  std::array<double, 2> window{};
  for (size_t i = 0; i < 2; ++i) {
    const toml::node& element = *array->get(i);
    if (const auto* n = element.as_integer()) window[i] = static_cast<double>(n->get());
    else if (const auto* f = element.as_floating_point()) window[i] = f->get();
    else fail(ctx, &element, k, "expected two numbers of seconds, got " + type_name(element));
  }
  if (!std::isfinite(window[0]) || !std::isfinite(window[1]) || window[0] < 0)
    fail(ctx, node, k, "t0 and t1 must be finite and >= 0 s, got [" + general_text(window[0]) +
                           ", " + general_text(window[1]) + "]");
  if (!(window[0] < window[1]))
    fail(ctx, node, k, "t0 must be < t1, got [" + general_text(window[0]) + ", " +
                           general_text(window[1]) + "]");
  return window;
}

ManifestRun read_run(const Context& ctx, const toml::table& run, const std::string& key,
                     const Manifest& m) {
  check_unknown_keys(ctx, run, key,
                    {"file", "current_a", "segment", "sample_rate_hz", "window_s", "columns"});
  ManifestRun r;
  r.where = prefix(ctx, &run) + " (" + key + ")";
  const auto current = number(ctx, run, "current_a", key + ".current_a");
  check(ctx, run, "current_a", key + ".current_a", current, [](double v) { return v >= 0; },
        "must be >= 0 A");
  check(ctx, run, "current_a", key + ".current_a", current, [](double v) { return v <= kMaxCoilCurrentA; },
        "must be <= " + general_text(kMaxCoilCurrentA) + " A (an MR damper coil takes 0 to 3 A; a current in mA?)");
  r.current_a = current;
  r.file = resolve_run_file(ctx, run, key + ".file");
  r.columns = read_run_columns(ctx, run, key, m);
  if (!current && !r.columns.current)
    fail(ctx, &run, key + ".current_a",
         "missing (each [[run]] needs current_a = …, or a current channel: [columns] current = \"…\")");
  r.segment = read_segment(ctx, run, key, r.columns);
  r.sample_rate_hz = positive(ctx, run, "sample_rate_hz", key + ".sample_rate_hz");
  r.window_s = read_window(ctx, run, key);
  return r;
}

std::string run_name(const ManifestRun& r) {
  return r.file.filename().string() + (r.segment ? " segment " + std::to_string(*r.segment) : "");
}

// Several runs may share a current (one damper at several strokes), but one
// acquisition listed twice would be fitted twice.
void check_not_listed_twice(const Context& ctx, const toml::table& run, const std::string& key,
                            const Manifest& m, const ManifestRun& r) {
  for (size_t j = 0; j < m.runs.size(); ++j)
    if (m.runs[j].file == r.file && m.runs[j].segment == r.segment)
      fail(ctx, run.get(r.segment ? "segment" : "file"), key + (r.segment ? ".segment" : ".file"),
           run_name(r) + " is also run[" + std::to_string(j + 1) +
               "]; list each acquisition once (segment = k picks one of several in a file)");
}

bool may_state_its_rate(const std::filesystem::path& file) {
  const auto ext = file.extension().string();
  return ext == ".csv" || ext == ".txt" || ext == ".CSV" || ext == ".TXT";
}

// Every run needs a sample rate: its own, the top-level one, a time column,
// or (a CSV export, checked when it is read) the rate its header states; and
// the filter must stay below every run's Nyquist frequency.
void check_run_sample_rate(const Context& ctx, const toml::table& root, const toml::table& run,
                           const std::string& key, const Manifest& m, const ManifestRun& r) {
  const auto rate = r.sample_rate_hz ? r.sample_rate_hz : m.sample_rate_hz;
  if (!rate && !r.columns.time && !may_state_its_rate(r.file))
    throw Error(ctx.file.string() + ": neither 'sample_rate_hz' nor '[columns] time' is set for " +
                key + " (" + run_name(r) + "); one is needed to know the sample rate (or set " +
                key + ".sample_rate_hz)");
  if (m.filter.cutoff_hz && r.sample_rate_hz && *m.filter.cutoff_hz >= *r.sample_rate_hz / 2) {
    const toml::table* filter = root.get_as<toml::table>("filter");
    fail(ctx, filter ? filter->get("cutoff_hz") : run.get("sample_rate_hz"), "filter.cutoff_hz",
         "must be below half the sample rate of " + key + " (" + general_text(*r.sample_rate_hz / 2) +
             " Hz), got " + general_text(*m.filter.cutoff_hz));
  }
}

// currents_a = [0, 0.25, …]: one non-negative current per acquisition.
std::vector<double> read_currents(const Context& ctx, const toml::table& block, const std::string& key) {
  const std::string k = key + ".currents_a";
  const toml::node* node = block.get("currents_a");
  if (!node) fail(ctx, &block, k, "missing (each [[file]] lists currents_a = [I0, I1, …], one per acquisition)");
  const toml::array* array = node->as_array();
  if (!array || array->empty())
    fail(ctx, node, k, "expected [I0, I1, …] A, one per acquisition of the file, got " +
                           (array ? std::string("an empty array") : type_name(*node)));
  std::vector<double> currents;
  for (const toml::node& element : *array) {
    double value = 0;
    if (const auto* n = element.as_integer()) value = static_cast<double>(n->get());
    else if (const auto* f = element.as_floating_point()) value = f->get();
    else fail(ctx, &element, k, "expected numbers of amperes, got " + type_name(element));
    if (!std::isfinite(value) || value < 0) fail(ctx, &element, k, "must be >= 0 A, got " + general_text(value));
    currents.push_back(value);
  }
  return currents;
}

// [[file]] file = "…", currents_a = [I0, I1, …]: a DAQ export holding one
// acquisition per current, in order; short for one [[run]] per acquisition
// (segment k at currents_a[k]). That the file holds exactly that many
// acquisitions is checked when it is read.
void read_file_blocks(const Context& ctx, const toml::table& root, Manifest& m) {
  const toml::node* node = root.get("file");
  if (!node) return;
  const toml::array* blocks = node->as_array();
  if (!blocks)
    fail(ctx, node, "file", "expected [[file]] blocks (an array of tables), got " + type_name(*node));
  for (size_t i = 0; i < blocks->size(); ++i) {
    const std::string key = "file[" + std::to_string(i + 1) + "]";
    const toml::node& entry = *blocks->get(i);
    const toml::table* block = entry.as_table();
    if (!block) fail(ctx, &entry, key, "expected a table, got " + type_name(entry));
    check_unknown_keys(ctx, *block, key, {"file", "currents_a", "sample_rate_hz", "columns"});
    ManifestRun r;
    r.file = resolve_run_file(ctx, *block, key + ".file");
    r.columns = read_run_columns(ctx, *block, key, m);
    if (!r.columns.events)
      fail(ctx, block, key, "needs [columns] events = \"…\" (the text column of DAQ Pause/Resume events the file "
                            "is split at into its acquisitions)");
    r.sample_rate_hz = positive(ctx, *block, "sample_rate_hz", key + ".sample_rate_hz");
    const std::vector<double> currents = read_currents(ctx, *block, key);
    r.file_acquisitions = currents.size();
    for (size_t k = 0; k < currents.size(); ++k) {
      ManifestRun run = r;
      run.current_a = currents[k];
      run.segment = static_cast<int>(k);
      run.where = prefix(ctx, block) + " (" + key + ", acquisition " + std::to_string(k) + ")";
      check_not_listed_twice(ctx, *block, key, m, run);
      check_run_sample_rate(ctx, root, *block, key, m, run);
      m.runs.push_back(std::move(run));
    }
  }
}

void read_runs(const Context& ctx, const toml::table& root, Manifest& m) {
  read_file_blocks(ctx, root, m);
  const toml::node* node = root.get("run");
  if (!node && !m.runs.empty()) return;
  if (!node)
    throw Error(ctx.file.string() +
                ": no runs; add one [[run]] block per coil current (file = \"…\", current_a = …), or a "
                "[[file]] block per DAQ export (file = \"…\", currents_a = [I0, I1, …])");
  const toml::array* runs = node->as_array();
  if (!runs)
    fail(ctx, node, "run", "expected [[run]] blocks (an array of tables), got " + type_name(*node));
  if (runs->empty()) fail(ctx, node, "run", "no runs; add one [[run]] block per coil current");
  for (size_t i = 0; i < runs->size(); ++i) {
    const std::string key = "run[" + std::to_string(i + 1) + "]";
    const toml::node& entry = *runs->get(i);
    const toml::table* run = entry.as_table();
    if (!run) fail(ctx, &entry, key, "expected a table, got " + type_name(entry));
    ManifestRun r = read_run(ctx, *run, key, m);
    check_not_listed_twice(ctx, *run, key, m, r);
    check_run_sample_rate(ctx, root, *run, key, m, r);
    m.runs.push_back(std::move(r));
  }
}

toml::table parse_toml(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) throw Error(file.string() + ": no such file");
  try {
    return toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    throw Error(file.string() + ":" + std::to_string(e.source().begin.line) + ":" +
                std::to_string(e.source().begin.column) +
                ": TOML syntax error: " + std::string(e.description()));
  }
}

}  // namespace

Manifest parse_manifest(const std::filesystem::path& file, const ManifestOptions& options) {
  Manifest m;
  m.file = file;
  const toml::table root = parse_toml(file);
  const Context ctx{file, &m.warnings, options.lenient};
  read_top_level(ctx, root, m);
  read_calibration(ctx, root, m);
  read_columns(ctx, root, m);
  read_csv_section(ctx, root, m);
  read_stroke(ctx, root, m);
  read_filter(ctx, root, m);
  read_span(ctx, root, m);
  read_model(ctx, root, m);
  read_fit(ctx, root, m);
  read_runs(ctx, root, m);
  return m;
}

}  // namespace mrid
