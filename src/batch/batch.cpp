#include "batch/batch.h"
#include "model/family/family.h"

#include "core/isolated.h"
#include "core/parallel.h"
#include "core/process_pool.h"

#include <algorithm>
#include <csignal>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <optional>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/campaign.h"
#include "io/manifest.h"
#include "io/mat.h"
#include "io/tomlpp.h"
#include "report/report.h"

namespace mrid {

namespace fs = std::filesystem;

namespace {

// Why a fitted campaign has no tables.
constexpr const char* kNoTablesNote =
    "the campaign holds several strokes and tables need one: pass --stroke F,X (Hz, mm), or run "
    "mrid tables --stroke F,X on its fit.json";

// Fitted (now or before) but without tables: a campaign of several strokes.
bool fitted_without_tables(const CampaignOutcome& c) {
  return (c.status == BatchStatus::fitted || c.status == BatchStatus::skipped) && !c.tables;
}

// ---------------------------------------------------------------- discovery

bool holds_bench_file(const fs::path& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".mat" && e.is_regular_file(ec) &&
        parse_bench_file_name(e.path().filename().string()))
      return true;
  }
  return false;
}

bool is_hidden(const fs::path& p) {
  const std::string name = p.filename().string();
  return !name.empty() && name[0] == '.';
}

// Canonical form for "is this the output root?" (it may not exist yet).
fs::path canonical_or_empty(const fs::path& p) {
  if (p.empty()) return {};
  std::error_code ec;
  const fs::path c = fs::weakly_canonical(fs::absolute(p), ec);
  return ec ? fs::path{} : c;
}

void visit(const fs::path& root, const fs::path& dir, const fs::path& skip,
           std::vector<BatchCampaign>& found) {
  const fs::path manifest = dir / "campaign.toml";
  std::error_code ec;
  const std::string rel = dir == root ? "." : fs::relative(dir, root, ec).generic_string();
  if (fs::is_regular_file(manifest, ec))
    found.push_back({rel, manifest, true});
  else if (holds_bench_file(dir))
    found.push_back({rel, dir, false});
  std::vector<fs::path> subdirs;
  for (const auto& e : fs::directory_iterator(dir, fs::directory_options::skip_permission_denied, ec)) {
    // Symlinked folders are not followed: an archive with a link back up
    // would otherwise be searched forever.
    if (e.is_symlink(ec) || !e.is_directory(ec) || is_hidden(e.path())) continue;
    if (!skip.empty() && canonical_or_empty(e.path()) == skip) continue;
    subdirs.push_back(e.path());
  }
  std::sort(subdirs.begin(), subdirs.end());
  for (const fs::path& sub : subdirs) visit(root, sub, skip, found);
}

}  // namespace

std::vector<BatchCampaign> discover_campaigns(const fs::path& root, const fs::path& skip) {
  if (!fs::is_directory(root))
    throw Error(root.string() + ": not a folder (mrid batch searches a folder for campaigns)");
  std::vector<BatchCampaign> found;
  visit(root, root, canonical_or_empty(skip), found);
  std::sort(found.begin(), found.end(),
            [](const BatchCampaign& a, const BatchCampaign& b) { return a.rel < b.rel; });
  return found;
}

// ---------------------------------------------------------------- config file

namespace {

struct ConfigReader {
  fs::path file;

  [[noreturn]] void fail(const toml::node* node, const std::string& key,
                         const std::string& why) const {
    std::string where = file.string();
    if (node && node->source().begin.line > 0)
      where += ":" + std::to_string(node->source().begin.line);
    throw Error(where + ": key '" + key + "': " + why);
  }

  void only_keys(const toml::table& t, const std::string& parent,
                 const std::set<std::string, std::less<>>& allowed) const {
    for (const auto& [key, node] : t) {
      if (allowed.count(key.str())) continue;
      const std::string full = parent.empty() ? std::string(key.str()) : parent + "." + std::string(key.str());
      fail(&node, full, "unknown key (a batch config holds thesis, [model], [filter], [span], [fit] and [tables])");
    }
  }

  const toml::table* section(const toml::table& t, std::string_view name, const std::string& full) const {
    const toml::node* n = t.get(name);
    if (!n) return nullptr;
    if (!n->is_table()) fail(n, full, "must be a table");
    return n->as_table();
  }

  std::optional<double> number(const toml::table& t, std::string_view name, const std::string& full) const {
    const toml::node* n = t.get(name);
    if (!n) return std::nullopt;
    if (auto v = n->value<double>(); v && (n->is_floating_point() || n->is_integer())) return *v;
    fail(n, full, "must be a number");
  }

  std::optional<std::int64_t> integer(const toml::table& t, std::string_view name, const std::string& full,
                                      std::int64_t min) const {
    const toml::node* n = t.get(name);
    if (!n) return std::nullopt;
    if (!n->is_integer()) fail(n, full, "must be an integer");
    const std::int64_t v = *n->value<std::int64_t>();
    if (v < min) fail(n, full, "must be >= " + std::to_string(min));
    return v;
  }

  std::optional<bool> boolean(const toml::table& t, std::string_view name, const std::string& full) const {
    const toml::node* n = t.get(name);
    if (!n) return std::nullopt;
    if (!n->is_boolean()) fail(n, full, "must be true or false");
    return *n->value<bool>();
  }

  std::map<std::string, double> parameters(const toml::table& fit, std::string_view name) const {
    // The thesis model's names and every family's; the chosen family checks its own.
    std::set<std::string, std::less<>> known = {"gamma", "beta", "A", "c0", "k0", "alpha", "f0", "n"};
    for (const Family* f : model_families())
      for (const ParameterSpec& p : f->parameters()) known.insert(p.name);
    std::map<std::string, double> out;
    const toml::table* t = section(fit, name, "fit." + std::string(name));
    if (!t) return out;
    for (const auto& [key, node] : *t) {
      const std::string full = "fit." + std::string(name) + "." + std::string(key.str());
      if (!known.count(key.str())) fail(&node, full, "not a parameter of any model family");
      out[std::string(key.str())] = *number(*t, key.str(), full);
    }
    return out;
  }
};

toml::table parse_config_file(const fs::path& file) {
  try {
    return toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    std::ostringstream m;
    m << file.string() << ":" << e.source().begin.line << ":" << e.source().begin.column << ": "
      << e.description();
    throw Error(m.str());
  }
}

}  // namespace

CampaignSettings parse_batch_config(const fs::path& file) {
  const toml::table root = parse_config_file(file);
  const ConfigReader r{file};
  CampaignSettings s;
  r.only_keys(root, "", {"thesis", "filter", "span", "fit", "model", "tables"});  // [tables]: parse_batch_tables
  if (const toml::table* t = r.section(root, "model", "model")) {
    r.only_keys(*t, "model", {"family", "degrees"});
    if (const toml::node* n = t->get("family")) {
      if (!n->is_string()) r.fail(n, "model.family", "must be a string");
      s.fit.model = *n->value<std::string>();
    }
    if (const toml::table* d = r.section(*t, "degrees", "model.degrees"))
      for (const auto& [key, node] : *d) {
        const std::string full = "model.degrees." + std::string(key.str());
        const auto v = r.integer(*d, key.str(), full, 0);
        if (*v > 6) r.fail(&node, full, "must be between 0 and 6");
        s.fit.degrees[std::string(key.str())] = static_cast<int>(*v);
      }
  }
  s.thesis = r.boolean(root, "thesis", "thesis").value_or(false);
  if (const toml::table* t = r.section(root, "filter", "filter")) {
    r.only_keys(*t, "filter", {"cutoff_hz", "zero_phase"});
    s.filter.cutoff_hz = r.number(*t, "cutoff_hz", "filter.cutoff_hz");
    if (s.filter.cutoff_hz && *s.filter.cutoff_hz <= 0)
      r.fail(t->get("cutoff_hz"), "filter.cutoff_hz", "must be > 0");
    s.filter.zero_phase = r.boolean(*t, "zero_phase", "filter.zero_phase");
  }
  if (const toml::table* t = r.section(root, "span", "span")) {
    r.only_keys(*t, "span", {"first_sample", "last_sample", "cycles", "skip_cycles"});
    if (auto v = r.integer(*t, "first_sample", "span.first_sample", 0)) s.span.first_sample = *v;
    if (auto v = r.integer(*t, "last_sample", "span.last_sample", 1)) s.span.last_sample = *v;
    if (auto v = r.integer(*t, "cycles", "span.cycles", 1)) s.span.cycles = static_cast<int>(*v);
    s.span.skip_cycles = r.number(*t, "skip_cycles", "span.skip_cycles");
    if (s.span.skip_cycles && *s.span.skip_cycles < 0)
      r.fail(t->get("skip_cycles"), "span.skip_cycles", "must be >= 0");
  }
  if (const toml::table* t = r.section(root, "fit", "fit")) {
    r.only_keys(*t, "fit", {"free_n", "robust", "multistart", "max_iterations", "start", "lower", "upper"});
    s.fit.free_n = r.boolean(*t, "free_n", "fit.free_n");
    s.fit.robust = r.boolean(*t, "robust", "fit.robust");
    if (auto v = r.integer(*t, "multistart", "fit.multistart", 1)) s.fit.multistart = static_cast<int>(*v);
    if (auto v = r.integer(*t, "max_iterations", "fit.max_iterations", 1))
      s.fit.max_iterations = static_cast<int>(*v);
    s.fit.start = r.parameters(*t, "start");
    s.fit.lower = r.parameters(*t, "lower");
    s.fit.upper = r.parameters(*t, "upper");
  }
  return s;
}

BatchTables parse_batch_tables(const fs::path& file) {
  const toml::table root = parse_config_file(file);
  const ConfigReader r{file};
  BatchTables b;
  const toml::table* t = r.section(root, "tables", "tables");
  if (!t) return b;
  r.only_keys(*t, "tables", {"v_min", "v_max", "v_step", "i_min", "i_max", "i_step", "f_min", "f_max", "f_step",
                             "thesis_grid", "from_data", "stroke"});
  const auto axis = [&](const char* prefix, AxisRequest& a) {
    const std::string p = prefix;
    a.min = r.number(*t, p + "_min", "tables." + p + "_min");
    a.max = r.number(*t, p + "_max", "tables." + p + "_max");
    a.step = r.number(*t, p + "_step", "tables." + p + "_step");
    if (a.step && !(*a.step > 0)) r.fail(t->get(p + "_step"), "tables." + p + "_step", "must be > 0");
  };
  axis("v", b.axes.velocity_mm_s);
  axis("i", b.axes.current_a);
  axis("f", b.axes.force_n);
  b.axes.thesis_grid = r.boolean(*t, "thesis_grid", "tables.thesis_grid").value_or(false);
  b.from_data = r.boolean(*t, "from_data", "tables.from_data").value_or(false);
  if (const toml::node* n = t->get("stroke")) {
    // The bounds of --stroke: far beyond any bench, so that a slip is not taken for a stroke.
    const toml::array* a = n->as_array();
    const auto in_range = [](const toml::node& e) {
      const auto v = e.value<double>();
      return (e.is_floating_point() || e.is_integer()) && v && *v > 0 && *v <= 1000;
    };
    if (!a || a->size() != 2 || !in_range((*a)[0]) || !in_range((*a)[1]))
      r.fail(n, "tables.stroke", "must be [FREQUENCY_HZ, AMPLITUDE_MM], both > 0 and at most 1000 (e.g. [2, 9.6])");
    b.stroke = Stroke{*(*a)[0].value<double>(), *(*a)[1].value<double>()};
  }
  return b;
}

nlohmann::json settings_json(const CampaignSettings& s) {
  auto opt = [](const auto& o) { return o ? nlohmann::json(*o) : nlohmann::json(nullptr); };
  nlohmann::json j = {{"thesis", s.thesis},
          {"filter", {{"cutoff_hz", opt(s.filter.cutoff_hz)}, {"zero_phase", opt(s.filter.zero_phase)}}},
          {"span",
           {{"first_sample", opt(s.span.first_sample)},
            {"last_sample", opt(s.span.last_sample)},
            {"cycles", opt(s.span.cycles)},
            {"skip_cycles", opt(s.span.skip_cycles)}}},
          {"fit",
           {{"free_n", opt(s.fit.free_n)},
            {"multistart", opt(s.fit.multistart)},
            {"max_iterations", opt(s.fit.max_iterations)},
            {"start", s.fit.start},
            {"lower", s.fit.lower},
            {"upper", s.fit.upper}}}};
  // Only when set, so archives re-fitted before model families keep their key.
  if (s.fit.model || !s.fit.degrees.empty())
    j["model"] = {{"family", opt(s.fit.model)}, {"degrees", s.fit.degrees}};
  return j;
}

// ---------------------------------------------------------------- input hash

namespace {

constexpr std::uint64_t kFnvOffset = 14695981039346656037ull;
constexpr std::uint64_t kFnvPrime = 1099511628211ull;

void fnv1a(std::uint64_t& h, const char* data, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= kFnvPrime;
  }
}

void hash_file(std::uint64_t& h, const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": cannot be read (for the up-to-date check)");
  char buffer[1 << 16];
  while (in) {
    in.read(buffer, sizeof buffer);
    fnv1a(h, buffer, static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw Error(file.string() + ": read error (for the up-to-date check)");
}

std::vector<fs::path> campaign_input_files(const BatchCampaign& c) {
  std::vector<fs::path> files;
  if (c.manifest) {
    files.push_back(c.source);
    // Only the run files are listed here; the fit itself judges the manifest's keys.
    for (const ManifestRun& run : parse_manifest(c.source, {.lenient = true}).runs) files.push_back(run.file);
  } else {
    for (const auto& e : fs::directory_iterator(c.source))
      if (e.is_regular_file() && e.path().extension() == ".mat" &&
          parse_bench_file_name(e.path().filename().string()))
        files.push_back(e.path());
  }
  return files;
}

std::string hex64(std::uint64_t v) {
  std::ostringstream s;
  s << std::hex << std::setw(16) << std::setfill('0') << v;
  return s.str();
}

}  // namespace

std::uint64_t hash_campaign_inputs(const BatchCampaign& campaign) {
  const fs::path base = campaign.manifest ? campaign.source.parent_path() : campaign.source;
  std::vector<std::pair<std::string, fs::path>> named;
  for (const fs::path& f : campaign_input_files(campaign))
    named.emplace_back(f.lexically_relative(base).generic_string(), f);
  std::sort(named.begin(), named.end());
  std::uint64_t h = kFnvOffset;
  for (const auto& [name, file] : named) {
    // The name is hashed too (with a terminator), so renaming a run file, or
    // moving bytes from one file to the next, changes the key.
    fnv1a(h, name.c_str(), name.size() + 1);
    hash_file(h, file);
  }
  return h;
}

// ---------------------------------------------------------------- one campaign

std::string to_string(ReportPolicy p) {
  switch (p) {
    case ReportPolicy::changed: return "changed";
    case ReportPolicy::failed: return "failed";
    case ReportPolicy::all: return "all";
    case ReportPolicy::none: return "none";
  }
  return "?";
}

ReportPolicy parse_report_policy(const std::string& text) {
  for (ReportPolicy p : {ReportPolicy::changed, ReportPolicy::failed, ReportPolicy::all, ReportPolicy::none})
    if (text == to_string(p)) return p;
  throw Error("--report: '" + text + "' is not one of changed, failed, all, none");
}

std::string to_string(BatchStatus s) {
  switch (s) {
    case BatchStatus::fitted: return "fitted";
    case BatchStatus::skipped: return "skipped";
    case BatchStatus::failed: return "failed";
    case BatchStatus::interrupted: return "interrupted";
  }
  return "?";
}

namespace {

bool stop_requested(const BatchOptions& o) { return o.stop && o.stop->load(); }

// What the outputs depend on besides the input bytes.
nlohmann::json effective_configuration(const BatchOptions& o) {
  const TableOptions& t = o.tables;
  // The axes as asked for: what they resolve to follows from the fit, which
  // follows from the inputs and settings.
  auto opt = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  auto axis = [&](const AxisRequest& a) { return nlohmann::json{opt(a.min), opt(a.max), opt(a.step)}; };
  nlohmann::json tables = {{"velocity_mm_s", axis(o.table_axes.velocity_mm_s)},
                           {"current_a", axis(o.table_axes.current_a)},
                           {"force_n", axis(o.table_axes.force_n)},
                           {"axes_from", o.table_axes.thesis_grid ? "thesis grid" : "fit"},
                           {"from_data", t.from_data},
                           {"steps_per_cycle", t.steps_per_cycle}};
  // Only when set, so that the stamps of batches without --stroke still hold.
  if (t.stroke) tables["stroke"] = {t.stroke->frequency_hz, t.stroke->amplitude_mm};
  return {{"settings", settings_json(o.settings)}, {"tables", tables}, {"allow_unconverged", o.allow_unconverged}};
}

// What an up-to-date campaign has; report.html is optional (ReportPolicy).
// A campaign of several strokes has no default tables (see fit_into).
std::vector<std::string> expected_outputs(bool with_tables) {
  std::vector<std::string> names = with_tables ? table_file_names() : std::vector<std::string>{};
  names.push_back("fit.json");
  return names;
}

std::optional<nlohmann::json> read_stamp(const fs::path& file) {
  std::ifstream in(file);
  if (!in) return std::nullopt;
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;  // a damaged stamp only means "refit"
  }
}

// The stamp's outcome when the stamp matches; std::nullopt = refit.
std::optional<CampaignOutcome> up_to_date(const fs::path& out_dir, const std::string& inputs,
                                          const nlohmann::json& config, const BatchOptions& o) {
  const auto stamp = read_stamp(out_dir / kBatchStampName);
  if (!stamp || !stamp->is_object()) return std::nullopt;
  if (stamp->value("mrid_version", "") != o.tool_version || stamp->value("inputs_fnv1a64", "") != inputs ||
      !stamp->contains("configuration") || (*stamp)["configuration"] != config)
    return std::nullopt;
  CampaignOutcome c;
  try {
    const nlohmann::json& r = stamp->at("result");
    c.runs = r.at("runs").get<int>();
    c.worst_nrmse = r.at("worst_nrmse").get<double>();
    c.fit_seconds = r.at("seconds").get<double>();
    c.converged = r.at("converged").get<bool>();
    c.tables = r.value("tables", true);
    c.has_report = r.value("report", false) && fs::is_regular_file(out_dir / "report.html");
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;
  }
  for (const std::string& name : expected_outputs(c.tables))
    if (!fs::is_regular_file(out_dir / name)) return std::nullopt;  // deleted by hand: redo
  return c;
}

void write_stamp(const fs::path& out_dir, const std::string& inputs, const nlohmann::json& config,
                 const CampaignOutcome& c, bool tables, const BatchOptions& o) {
  const nlohmann::json stamp = {
      {"mrid_version", o.tool_version},
      {"source", c.source.string()},
      {"inputs_fnv1a64", inputs},
      {"configuration", config},
      {"result",
       {{"runs", c.runs},
        {"worst_nrmse", c.worst_nrmse},
        {"seconds", c.fit_seconds},
        {"converged", c.converged},
        {"tables", tables},
        {"report", c.has_report}}}};
  write_text_atomically(out_dir / kBatchStampName, [&](std::ostream& out) { out << stamp.dump(2) << "\n"; });
}

// Leftovers of an abandoned write: write_atomically's `.NAME.tmp.PID.N` files,
// write_tables' staged `.mrid-staged-…` files and older versions' staging folders.
void remove_temporaries(const fs::path& out_dir) {
  std::error_code ec;
  if (!fs::is_directory(out_dir, ec)) return;
  std::vector<fs::path> doomed;
  for (const auto& e : fs::directory_iterator(out_dir, ec)) {
    const std::string name = e.path().filename().string();
    if ((name.size() > 1 && name[0] == '.' && name.find(".tmp.") != std::string::npos) ||
        name.rfind(kStagedTablePrefix, 0) == 0 || name.rfind(".mrid-tables-staging-", 0) == 0)
      doomed.push_back(e.path());
  }
  for (const fs::path& p : doomed) fs::remove_all(p, ec);
}

template <class Summary>
std::string unconverged_reason(const Summary& s) {
  std::string why;
  for (const auto& r : s.runs)
    if (!r.converged) why += (why.empty() ? "" : ", ") + r.file;
  if (!why.empty()) why = "fit did not converge for " + why;
  if (!s.joint.converged)
    why += std::string(why.empty() ? "" : "; ") + "joint model did not converge (" + s.joint.termination + ")";
  return why + " (pass --allow-unconverged to accept it)";
}

struct Interrupted {};

void check_stop(const BatchOptions& o) {
  if (stop_requested(o)) throw Interrupted{};
}

void draw_report(const BatchCampaign& bc, const fs::path& out_dir, const CampaignSettings& effective,
                 const BatchOptions& o, const FitRecord* record = nullptr,
                 const TableSet* tables = nullptr, const Campaign* campaign = nullptr) {
  ReportOptions ro;
  ro.record = record;
  ro.tables = tables;
  ro.campaign_data = campaign;
  ro.fit_json = out_dir / "fit.json";
  ro.campaign = bc.source;
  ro.settings = effective;
  ro.tool_version = o.tool_version;
  ro.gnuplot = o.gnuplot;
  write_report(out_dir, ro);
}

bool wants_report(ReportPolicy p, bool failed) {
  return p == ReportPolicy::all || p == ReportPolicy::changed || (p == ReportPolicy::failed && failed);
}

struct Fitted {
  std::string unacceptable;  // why the fit is not accepted (unconverged); empty when fine
  bool tables = false;
};

// Fit, fit.json, tables, report (as the policy says); the stamp is the caller's.
Fitted fit_into(const BatchCampaign& bc, const fs::path& out_dir, const BatchOptions& o, CampaignOutcome& c) {
  Campaign campaign = load_campaign(bc.source, o.settings.manifest);
  check_stop(o);
  const CampaignSettings effective = merge_settings(o.settings, campaign);
  // The fit consumes its traces; a report draws them (reading them again cost
  // a report ~15 ms: the .mat readers' processes).
  std::optional<Campaign> for_report;
  if (o.report != ReportPolicy::none) for_report = campaign;
  const FitRecord record = fit_campaign_record(std::move(campaign), o.settings, o.tool_version);
  const auto tally = [&c](const auto& runs) {
    c.runs = static_cast<int>(runs.size());
    for (const auto& r : runs) c.worst_nrmse = std::max(c.worst_nrmse, r.nrmse);
  };
  if (record.family)
    tally(record.family->runs);
  else
    tally(record.summary.runs);
  c.converged = record.all_converged();
  check_stop(o);

  std::error_code made;
  fs::create_directories(out_dir, made);
  if (made) throw Error(out_dir.string() + ": cannot create the output folder: " + made.message());
  const fs::path fit_json = out_dir / "fit.json";
  write_fit_json(fit_json, record);
  check_stop(o);

  Fitted f;
  std::optional<TableSet> tables;
  // A campaign of several strokes has no default stroke for its tables
  // (`mrid tables --stroke` makes them); the fit itself is what a re-fit needs.
  if (o.tables.stroke || record.has_single_stroke()) {
    TableOptions table_options = o.tables;
    table_options.stroke = table_stroke(record, table_options, fit_json.string());
    resolve_table_axes(record, *table_options.stroke, o.table_axes, table_options);
    tables = build_tables(record, table_options);
    TableProvenance provenance;
    provenance.fit_json = fit_json;
    provenance.model = table_model_json(record);
    provenance.options = table_options;
    if (table_options.force_from_forward)
      provenance.options.force_n = forward_force_axis(*tables, *table_options.force_from_forward);
    provenance.stroke = *table_options.stroke;
    provenance.axes_from = o.table_axes.thesis_grid ? "thesis grid" : "fit";
    write_tables(out_dir, *tables, provenance);
    f.tables = true;
  } else {
    // Tables of an earlier fit (before a stroke was added) would contradict
    // the new fit.json, and a controller would load them.
    std::error_code gone;
    for (const std::string& name : table_file_names()) fs::remove(out_dir / name, gone);
  }
  if (!c.converged && !o.allow_unconverged)
    f.unacceptable = record.family ? unconverged_reason(*record.family) : unconverged_reason(record.summary);

  // A report from an earlier fit would contradict the new fit.json.
  std::error_code ec;
  fs::remove(out_dir / "report.html", ec);
  if (wants_report(o.report, !f.unacceptable.empty())) {
    check_stop(o);
    draw_report(bc, out_dir, effective, o, &record, tables ? &*tables : nullptr,
                for_report ? &*for_report : nullptr);
    c.report_drawn = c.has_report = true;
  }
  return f;
}

// An up-to-date campaign under --report all: its report redrawn from its fit.json.
void redraw_report(const BatchCampaign& bc, const fs::path& out_dir, const std::string& inputs,
                   const nlohmann::json& config, CampaignOutcome& c, const BatchOptions& o) {
  const Campaign campaign = load_campaign(bc.source, o.settings.manifest);
  const CampaignSettings effective = merge_settings(o.settings, campaign);
  draw_report(bc, out_dir, effective, o, nullptr, nullptr, &campaign);
  c.report_drawn = c.has_report = true;
  const auto stamp = read_stamp(out_dir / kBatchStampName);
  write_stamp(out_dir, inputs, config, c, stamp ? (*stamp)["result"].value("tables", true) : true, o);
}

}  // namespace

CampaignOutcome process_campaign(const BatchCampaign& bc, const BatchOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const fs::path out_dir = bc.rel == "." ? o.out_root : o.out_root / bc.rel;
  CampaignOutcome c;
  c.rel = bc.rel;
  c.source = bc.source;
  c.output = out_dir;
  try {
    const std::string inputs = hex64(hash_campaign_inputs(bc));
    const nlohmann::json config = effective_configuration(o);
    if (!o.force) {
      if (auto done = up_to_date(out_dir, inputs, config, o)) {
        done->rel = c.rel, done->source = c.source, done->output = c.output;
        done->status = BatchStatus::skipped;
        done->reason = "up to date";
        if (o.report == ReportPolicy::all) {
          check_stop(o);
          redraw_report(bc, out_dir, inputs, config, *done, o);
        }
        done->seconds = elapsed();
        return *done;
      }
    }
    check_stop(o);
    // The old stamp goes first: from here on the folder's outputs are in
    // flux, and only a new stamp may vouch for them again.
    std::error_code ec;
    fs::remove(out_dir / kBatchStampName, ec);
    remove_temporaries(out_dir);
    const Fitted fitted = fit_into(bc, out_dir, o, c);
    c.seconds = c.fit_seconds = elapsed();
    if (!fitted.unacceptable.empty()) {
      c.status = BatchStatus::failed;
      c.reason = fitted.unacceptable;
      return c;
    }
    c.tables = fitted.tables;
    write_stamp(out_dir, inputs, config, c, fitted.tables, o);
    c.status = BatchStatus::fitted;
  } catch (const Interrupted&) {
    c.status = BatchStatus::interrupted;
    c.reason = "interrupted while fitting (outputs incomplete; rerun to finish)";
  } catch (const std::exception& e) {
    // A signal also reaches gnuplot (same process group) and surfaces here
    // as a gnuplot failure: that is the interrupt, not a broken campaign.
    c.status = stop_requested(o) ? BatchStatus::interrupted : BatchStatus::failed;
    c.reason = stop_requested(o) ? std::string("interrupted (") + e.what() + ")" : e.what();
  }
  if (c.status == BatchStatus::interrupted) remove_temporaries(out_dir);
  c.seconds = elapsed();
  return c;
}

// ---------------------------------------------------------------- the batch

bool BatchResult::any_failed() const {
  return std::any_of(campaigns.begin(), campaigns.end(),
                     [](const CampaignOutcome& c) { return c.status == BatchStatus::failed; });
}

namespace {

std::vector<BatchCampaign> select_campaigns(const BatchOptions& o) {
  std::vector<BatchCampaign> all = discover_campaigns(o.root, o.out_root);
  if (o.only.empty()) return all;
  std::vector<BatchCampaign> chosen;
  for (const std::string& rel : o.only) {
    const std::string wanted = fs::path(rel).lexically_normal().generic_string();
    auto it = std::find_if(all.begin(), all.end(), [&](const BatchCampaign& c) {
      return c.rel == wanted || c.rel + "/" == wanted;
    });
    if (it == all.end())
      throw Error(o.root.string() + ": no campaign '" + rel + "' below it (see mrid batch --list)");
    chosen.push_back(*it);
  }
  return chosen;
}

// A campaign's outcome as its worker process sends it back.
nlohmann::json outcome_json(const CampaignOutcome& c) {
  return {{"status", to_string(c.status)}, {"reason", c.reason},       {"runs", c.runs},
          {"worst_nrmse", c.worst_nrmse},  {"seconds", c.seconds},     {"fit_seconds", c.fit_seconds},
          {"converged", c.converged},      {"report_drawn", c.report_drawn}, {"has_report", c.has_report},
          {"tables", c.tables}};
}

BatchStatus status_named(const std::string& name) {
  for (BatchStatus s : {BatchStatus::fitted, BatchStatus::skipped, BatchStatus::failed, BatchStatus::interrupted})
    if (to_string(s) == name) return s;
  throw Error("worker process: unknown campaign status '" + name + "'");
}

// `base` names the campaign; a worker that died says nothing else.
CampaignOutcome outcome_of(const TaskEnd& end, const CampaignOutcome& base) {
  CampaignOutcome c;
  c.rel = base.rel, c.source = base.source, c.output = base.output;
  c.status = BatchStatus::failed;
  if (!end.returned) {
    c.reason = end.signal != 0 ? "mrid crashed on this campaign (" + signal_name(end.signal) + "); `mrid fit` on it alone shows where"
               : !end.payload.empty() ? end.payload
                                      : "the worker process ended with exit status " + std::to_string(end.exit_status);
    return c;
  }
  const nlohmann::json j = nlohmann::json::parse(end.payload);
  c.status = status_named(j.at("status").get<std::string>());
  c.reason = j.at("reason").get<std::string>();
  c.runs = j.at("runs").get<int>();
  c.worst_nrmse = j.at("worst_nrmse").get<double>();
  c.seconds = j.at("seconds").get<double>();
  c.fit_seconds = j.at("fit_seconds").get<double>();
  c.converged = j.at("converged").get<bool>();
  c.report_drawn = j.at("report_drawn").get<bool>();
  c.has_report = j.at("has_report").get<bool>();
  c.tables = j.at("tables").get<bool>();
  return c;
}

}  // namespace

BatchResult run_batch(const BatchOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const std::vector<BatchCampaign> campaigns = select_campaigns(options);
  BatchResult result;
  result.campaigns.resize(campaigns.size());
  for (std::size_t i = 0; i < campaigns.size(); ++i) {
    CampaignOutcome& c = result.campaigns[i];
    c.rel = campaigns[i].rel;
    c.source = campaigns[i].source;
    c.output = campaigns[i].rel == "." ? options.out_root : options.out_root / campaigns[i].rel;
    c.status = BatchStatus::interrupted;
    c.reason = "not started (batch interrupted)";
  }
  const int cores = static_cast<int>(usable_cores());
  const int jobs = std::max(1, std::min<int>(options.jobs > 0 ? options.jobs : cores,
                                             static_cast<int>(std::max<std::size_t>(1, campaigns.size()))));
  result.jobs = jobs;
  BatchOptions per_campaign = options;
  // Parallel campaigns already fill the cores; threads inside each fit on
  // top would only contend.
  if (jobs > 1 && per_campaign.settings.threads == 0) per_campaign.settings.threads = 1;

  // matio loaded once here, not in every campaign's process. Without it a
  // campaign that reads a .mat file reports that, naming its file.
  try {
    load_mat_reader();
  } catch (const Error&) {
  }
  // One gnuplot per job, kept for every campaign's report instead of one
  // started per report.
  std::optional<ReportGnuplots> gnuplots;
  if (options.report != ReportPolicy::none) gnuplots.emplace(jobs, options.gnuplot);
  // Each campaign in a process of its own (see core/process_pool.h); its
  // outcome comes back as JSON. A stop (SIGINT/SIGTERM) is passed on to the
  // running campaigns, which finish their current step and clean up.
  ProcessPoolOptions pool;
  pool.jobs = jobs;
  pool.stop = [&options] { return stop_requested(options); };
  pool.forward_signal = SIGINT;
  std::size_t done = 0;
  run_process_pool(
      campaigns.size(), pool,
      [&](std::size_t i) { return outcome_json(process_campaign(campaigns[i], per_campaign)).dump(); },
      [&](std::size_t i, const TaskEnd& end) {
        CampaignOutcome& c = result.campaigns[i];
        c = outcome_of(end, c);
        ++done;
        if (options.progress) options.progress({done, campaigns.size(), &c});
      });
  result.interrupted = std::any_of(result.campaigns.begin(), result.campaigns.end(),
                                   [](const CampaignOutcome& c) { return c.status == BatchStatus::interrupted; });
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

nlohmann::json batch_json(const BatchResult& r, const BatchOptions& o) {
  nlohmann::json campaigns = nlohmann::json::array();
  std::map<std::string, int> counts = {{"fitted", 0}, {"skipped", 0}, {"failed", 0}, {"interrupted", 0}};
  for (const CampaignOutcome& c : r.campaigns) {
    ++counts[to_string(c.status)];
    nlohmann::json j = {{"campaign", c.rel},
                        {"source", c.source.string()},
                        {"output", c.output.string()},
                        {"status", to_string(c.status)},
                        {"reason", c.reason},
                        {"seconds", c.seconds},
                        {"report", c.report_drawn ? "drawn" : c.has_report ? "kept" : "none"}};
    if (c.status == BatchStatus::fitted || c.status == BatchStatus::skipped ||
        (c.status == BatchStatus::failed && c.runs > 0)) {
      j["runs"] = c.runs;
      j["worst_nrmse"] = c.worst_nrmse;
      j["converged"] = c.converged;
      j["fit_seconds"] = c.fit_seconds;
    }
    if (c.status == BatchStatus::fitted || c.status == BatchStatus::skipped) j["tables"] = c.tables;
    if (fitted_without_tables(c)) j["tables_note"] = kNoTablesNote;
    campaigns.push_back(std::move(j));
  }
  const std::string status = r.interrupted ? "interrupted" : r.any_failed() ? "failed" : "ok";
  return {{"mrid_version", o.tool_version},
          {"root", o.root.string()},
          {"out_root", o.out_root.string()},
          {"jobs", r.jobs},
          {"force", o.force},
          {"report_policy", to_string(o.report)},
          {"configuration", effective_configuration(o)},
          {"seconds", r.seconds},
          {"status", status},
          {"counts", counts},
          {"campaigns", campaigns}};
}

std::string batch_summary_table(const BatchResult& r) {
  bool untabled = false;
  std::size_t width = 8;
  for (const CampaignOutcome& c : r.campaigns) width = std::max(width, c.rel.size());
  std::ostringstream s;
  char line[64];
  s << std::left << std::setw(static_cast<int>(width)) << "campaign" << "  runs  worst NRMSE    fit s  status\n";
  for (const CampaignOutcome& c : r.campaigns) {
    s << std::left << std::setw(static_cast<int>(width)) << c.rel;
    const bool has_fit = c.runs > 0 && c.status != BatchStatus::interrupted;
    if (has_fit)
      std::snprintf(line, sizeof line, "  %4d  %9.3f %%  %7.2f  ", c.runs, 100.0 * c.worst_nrmse, c.fit_seconds);
    else
      std::snprintf(line, sizeof line, "  %4s  %11s  %7s  ", "-", "-", "-");
    s << line;
    switch (c.status) {
      case BatchStatus::fitted: s << "fitted"; break;
      case BatchStatus::skipped: s << "skipped (up to date)"; break;
      case BatchStatus::failed: s << "FAILED"; break;
      case BatchStatus::interrupted: s << "interrupted"; break;
    }
    if (fitted_without_tables(c)) s << ", no tables";
    s << "\n";
    untabled = untabled || fitted_without_tables(c);
  }
  if (untabled) s << "no tables: " << kNoTablesNote << "\n";
  return s.str();
}

}  // namespace mrid
