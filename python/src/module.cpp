// mrid._mrid: the Python module's compiled part (pybind11). Thin: each
// function maps Python values onto what the command of the same name fills
// (the flags' structs of src/cli/*_flags.h, parsed by their own CLI11
// definitions) and calls the same entry points (fit/pipeline.h,
// fit/validate.h, tables/tables.h, damper/damper.h). mrid/__init__.py holds
// the public functions and their documentation.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cli/fit_flags.h"
#include "cli/fit_json_arg.h"
#include "cli/fit_messages.h"
#include "cli/table_flags.h"
#include "cli/validate_flags.h"
#include "core/error.h"
#include "damper/damper.h"
#include "fit/fit_json.h"
#include "fit/pipeline.h"
#include "fit/validate.h"
#include "fit/validate_json.h"
#include "io/campaign.h"
#include "io/run_selection.h"
#include "tables/tables.h"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace mrid::python {

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// A fit in memory, and the file it was read from or saved to (named in
// messages; empty for a fit made here and not yet saved).
struct Fit {
  FitRecord record;
  std::string path;
  std::vector<std::string> warnings;
};

// A value of a keyword argument as the command line spells it: a float by
// its shortest round-trip text (the flag parses back to the same double).
std::string argument_text(const py::handle& value, const std::string& key) {
  if (py::isinstance<py::bool_>(value))
    throw py::type_error("option '" + key + "' takes a value, not True or False");
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  if (py::hasattr(value, "__fspath__")) return py::module_::import("os").attr("fspath")(value).cast<std::string>();
  const auto object = py::reinterpret_borrow<py::object>(value);
  if (py::hasattr(value, "__index__")) return py::str(py::int_(object)).cast<std::string>();
  if (py::hasattr(value, "__float__")) return py::repr(py::float_(object)).cast<std::string>();
  throw py::type_error("option '" + key + "': expected a number or a string, got " +
                       py::type::handle_of(value).attr("__name__").cast<std::string>());
}

std::string option_names(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* o : app.get_options())
    for (std::string name : o->get_lnames()) {
      std::replace(name.begin(), name.end(), '-', '_');
      names.push_back(name);
    }
  std::sort(names.begin(), names.end());
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// The arguments of one option's value: a list or tuple repeats the flag, a
// dict gives NAME=VALUE items (--start, --degree).
void add_arguments(std::vector<std::string>& args, const std::string& flag, const std::string& key,
                   const py::handle& value) {
  if (py::isinstance<py::dict>(value)) {
    for (const auto& [name, v] : value.cast<py::dict>())
      args.push_back(flag + "=" + py::str(name).cast<std::string>() + "=" + argument_text(v, key));
  } else if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
    for (const py::handle& v : value) args.push_back(flag + "=" + argument_text(v, key));
  } else {
    args.push_back(flag + "=" + argument_text(value, key));
  }
}

// Keyword arguments as the flags of `app`: name_with_underscores=value is
// --name-with-underscores=VALUE (one argument: a negative value is not taken
// for a flag); True sets a switch; False and None leave an option unset.
std::vector<std::string> flag_arguments(const CLI::App& app, const py::dict& options, const std::string& function) {
  std::vector<std::string> args;
  for (const auto& [k, value] : options) {
    const std::string key = py::str(k).cast<std::string>();
    std::string flag = "--" + key;
    std::replace(flag.begin(), flag.end(), '_', '-');
    const CLI::Option* option = app.get_option_no_throw(flag);
    if (!option || key.find('-') != std::string::npos)
      throw py::type_error(function + "() got an unexpected keyword argument '" + key + "' (its options: " +
                           option_names(app) + ")");
    if (value.is_none()) continue;
    if (option->get_expected_max() != 0) {
      add_arguments(args, flag, key, value);
    } else if (!py::isinstance<py::bool_>(value)) {
      throw py::type_error("option '" + key + "' is a switch: True or False");
    } else if (value.cast<bool>()) {
      args.push_back(flag);
    }
  }
  return args;
}

// Parses keyword arguments with the command's own flag definitions (their
// checks and messages). `add` adds them to an empty app.
template <class Add>
void parse_options(const py::dict& options, const std::string& function, Add add) {
  CLI::App app{function};
  app.set_help_flag();
  add(app);
  std::vector<std::string> args = flag_arguments(app, options, function);
  std::reverse(args.begin(), args.end());  // CLI11 takes them last first
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    throw Error(function + "(): " + e.what());
  }
}

// Warnings the way Python reports them (once per call site and text by default).
void warn(const std::vector<std::string>& warnings) {
  const py::object category = py::module_::import("mrid").attr("MridWarning");
  for (const std::string& w : warnings)
    if (PyErr_WarnEx(category.ptr(), w.c_str(), 2) != 0) throw py::error_already_set();
}

Fit finish_fit(FitRecord record, std::vector<std::string> warnings, bool allow_unconverged) {
  for (const std::string& w : cli::fit_warnings(record)) warnings.push_back(w);
  const std::vector<std::string> unconverged = cli::unconverged_fits(record);
  if (!unconverged.empty() && !allow_unconverged) {
    std::string text;
    for (const std::string& m : unconverged) text += (text.empty() ? "" : "; ") + m;
    throw Error(text + " (pass allow_unconverged=True to accept the fit)");
  }
  warn(warnings);
  return Fit{std::move(record), "", std::move(warnings)};
}

Fit fit_campaign_path(const std::string& campaign_path, const py::dict& options, bool allow_unconverged) {
  cli::FitFlags flags;
  parse_options(options, "mrid.fit", [&](CLI::App& app) { cli::add_fit_flags(app, flags); });
  const CampaignSettings settings = cli::fit_settings(flags);
  std::vector<std::string> warnings;
  FitRecord record;
  {
    py::gil_scoped_release unlocked;
    Campaign campaign = load_campaign(campaign_path, settings.manifest);
    select_runs(campaign, flags.selection);
    warnings = campaign.warnings;
    record = fit_campaign_record(std::move(campaign), settings, MRID_VERSION);
  }
  return finish_fit(std::move(record), std::move(warnings), allow_unconverged);
}

Eigen::VectorXd vector_of(const py::handle& value, const std::string& what) {
  const Array a = Array::ensure(value);
  if (!a || a.ndim() != 1) throw py::value_error(what + ": expected a one-dimensional array of numbers");
  return Eigen::Map<const Eigen::VectorXd>(a.data(), a.shape(0));
}

ArrayRun array_run(const py::handle& item, std::size_t index) {
  const std::string where = "runs[" + std::to_string(index) + "]";
  if (!py::isinstance<py::dict>(item)) throw py::type_error(where + ": expected a dict with t or rate, x, F and current");
  const py::dict d = item.cast<py::dict>();
  for (const auto& [k, v] : d) {
    const std::string key = py::str(k).cast<std::string>();
    if (key != "t" && key != "rate" && key != "x" && key != "F" && key != "current" && key != "name")
      throw py::type_error(where + ": unknown key '" + key + "' (keys: t or rate, x, F, current, name)");
  }
  for (const char* key : {"x", "F", "current"})
    if (!d.contains(key)) throw py::type_error(where + ": no '" + std::string(key) + "'");
  ArrayRun run;
  run.name = d.contains("name") ? py::str(d["name"]).cast<std::string>() : "run" + std::to_string(index + 1);
  if (d.contains("t")) run.time_s = vector_of(d["t"], where + "['t']");
  if (d.contains("rate")) run.sample_rate_hz = py::float_(d["rate"]).cast<double>();
  run.displacement_mm = vector_of(d["x"], where + "['x']");
  run.force_n = vector_of(d["F"], where + "['F']");
  run.current_a = py::float_(d["current"]).cast<double>();
  return run;
}

Fit fit_arrays(const py::sequence& runs, const std::string& name, std::optional<std::pair<double, double>> stroke,
               const py::dict& options, bool allow_unconverged) {
  cli::FitFlags flags;
  parse_options(options, "mrid.fit_arrays", [&](CLI::App& app) { cli::add_fit_flags(app, flags); });
  const CampaignSettings settings = cli::fit_settings(flags);
  std::vector<ArrayRun> arrays;
  for (std::size_t i = 0; i < runs.size(); ++i) arrays.push_back(array_run(runs[i], i));
  FitRecord record;
  {
    py::gil_scoped_release unlocked;
    Campaign campaign = array_campaign(name, std::move(arrays), stroke ? std::optional(stroke->first) : std::nullopt,
                                       stroke ? std::optional(stroke->second) : std::nullopt);
    select_runs(campaign, flags.selection);
    record = fit_campaign_record(std::move(campaign), settings, MRID_VERSION);
  }
  return finish_fit(std::move(record), {}, allow_unconverged);
}

// A fit.json, or the output folder of `mrid fit` holding one: the commands'
// own check of their FIT argument.
fs::path fit_json_in(std::string path) {
  if (const std::string problem = cli::fit_json_path()(path); !problem.empty()) throw Error(problem);
  return path;
}

Fit load_fit(const std::string& path) {
  const fs::path file = fit_json_in(path);
  Fit f{read_fit_json(file), file.string(), {}};
  if (const auto w = newer_writer_warning(f.record, file.string(), MRID_VERSION)) f.warnings.push_back(*w);
  warn(f.warnings);
  return f;
}

py::object json_value(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

void save_fit(Fit& f, const fs::path& path) {
  fs::path file = path;
  if (fs::is_directory(file)) file /= "fit.json";
  write_fit_json(file, f.record);
  f.path = file.string();
}

// The joint model's parameters at the currents of the fit's constant runs
// (its current range when it has none), with their units.
py::dict parameters(const Fit& f) {
  const Damper d(f.record);
  std::vector<double> currents;
  if (f.record.family)
    for (const FamilyRunFit& r : f.record.family->runs) currents.push_back(r.current_a);
  else
    for (const RunFit& r : f.record.summary.runs) currents.push_back(r.current_a);
  if (currents.empty()) currents = {d.current_min_a(), d.current_max_a()};
  std::sort(currents.begin(), currents.end());
  currents.erase(std::unique(currents.begin(), currents.end()), currents.end());
  Eigen::MatrixXd values(d.parameter_count(), static_cast<Eigen::Index>(currents.size()));
  for (std::size_t k = 0; k < currents.size(); ++k) d.parameters(currents[k], values.col(static_cast<Eigen::Index>(k)).data());
  py::dict out;
  const Eigen::VectorXd current_axis = Eigen::Map<const Eigen::VectorXd>(currents.data(), static_cast<Eigen::Index>(currents.size()));
  for (int j = 0; j < d.parameter_count(); ++j) {
    py::dict p;
    p["unit"] = d.parameter_units()[static_cast<std::size_t>(j)];
    p["current_a"] = current_axis;
    p["values"] = Eigen::VectorXd(values.row(j).transpose());
    out[py::str(d.parameter_names()[static_cast<std::size_t>(j)])] = p;
  }
  return out;
}

py::dict validate_fit(const Fit& f, const std::string& campaign, const py::dict& options) {
  cli::ValidateFlags flags;
  parse_options(options, "Fit.validate", [&](CLI::App& app) { cli::add_validate_flags(app, flags); });
  ValidateOptions vo;
  vo.fit_json = f.path;
  vo.campaign = campaign;
  vo.settings = cli::validate_settings(flags);
  vo.selection = flags.selection;
  vo.calibrate_level_s = flags.calibrate_level_s;
  vo.tool_version = MRID_VERSION;
  nlohmann::json j;
  {
    py::gil_scoped_release unlocked;
    j = to_json(validate(f.record, vo));
  }
  return json_value(j);
}

// A row-major grid as a rows × cols array.
template <class T, class G>
py::array_t<T> grid_array(const G& g) {
  py::array_t<T> a({static_cast<py::ssize_t>(g.rows), static_cast<py::ssize_t>(g.cols)});
  std::copy(g.values.begin(), g.values.end(), a.mutable_data());
  return a;
}

py::array_t<double> axis_array(const std::vector<double>& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

py::dict tables(const Fit& f, std::optional<std::pair<double, double>> stroke, const py::dict& options) {
  cli::TableFlags flags;
  parse_options(options, "Fit.tables", [&](CLI::App& app) {
    cli::add_table_flags(&app, flags);
    app.add_option("--stroke", flags.stroke);
  });
  if (stroke)
    flags.stroke = argument_text(py::float_(stroke->first), "stroke") + "," + argument_text(py::float_(stroke->second), "stroke");
  const std::string name = f.path.empty() ? "the fit" : f.path;
  TableOptions to;
  TableSet t;
  {
    py::gil_scoped_release unlocked;
    to = cli::table_options(f.record, flags, name);
    t = build_tables(f.record, to);
  }
  py::dict out;
  out["velocity_mm_s"] = axis_array(t.velocity_mm_s);
  out["current_a"] = axis_array(t.current_a);
  out["force_n"] = axis_array(t.force_n);
  out["force_accel_n"] = grid_array<double>(t.force_accel_n);
  out["force_decel_n"] = grid_array<double>(t.force_decel_n);
  out["force_accel_flags"] = grid_array<std::uint8_t>(t.force_accel_flags);
  out["force_decel_flags"] = grid_array<std::uint8_t>(t.force_decel_flags);
  out["current_accel_a"] = grid_array<double>(t.current_accel_a);
  out["current_decel_a"] = grid_array<double>(t.current_decel_a);
  out["current_accel_saturation"] = grid_array<std::uint8_t>(t.current_accel_saturation);
  out["current_decel_saturation"] = grid_array<std::uint8_t>(t.current_decel_saturation);
  out["stroke"] = py::make_tuple(to.stroke->frequency_hz, to.stroke->amplitude_mm);
  out["peak_velocity_mm_s"] = t.peak_velocity_mm_s;
  out["source"] = t.source;
  out["warnings"] = t.warnings;
  return out;
}

// The current as a per-sample vector: a number is held constant.
Eigen::VectorXd current_samples(const py::handle& current, Eigen::Index n) {
  if (py::isinstance<py::float_>(current) || py::isinstance<py::int_>(current))
    return Eigen::VectorXd::Constant(n, current.cast<double>());
  return vector_of(current, "current");
}

// As `mrid simulate` drives the model: from rest at the first sample, the
// signal as given, thesis-model substeps as `mrid validate` chooses them.
py::dict simulate(Damper& d, const py::handle& t_in, const py::handle& x_in, const py::handle& current,
                  const py::object& v_in) {
  const Eigen::VectorXd t = vector_of(t_in, "t"), x = vector_of(x_in, "x");
  const Eigen::VectorXd i = current_samples(current, t.size());
  Damper::Simulation s;
  if (v_in.is_none()) {
    py::gil_scoped_release unlocked;
    d.set_rk4_substeps(d.validate_rk4_substeps(x));
    s = d.simulate(t, x, i);
  } else {
    const Eigen::VectorXd v = vector_of(v_in, "v");
    py::gil_scoped_release unlocked;
    d.set_rk4_substeps(d.validate_rk4_substeps(x));
    s = d.simulate(t, x, v, i);
  }
  py::dict out;
  out["force_n"] = std::move(s.force_n);
  out["coil_current_a"] = std::move(s.coil_current_a);
  for (int j = 0; j < d.state_count(); ++j) out[py::str(d.state_names()[static_cast<std::size_t>(j)])] = Eigen::VectorXd(s.states.col(j));
  return out;
}

Eigen::VectorXd damper_state(const Damper& d) {
  Eigen::VectorXd s(d.state_count());
  d.state(s.data());
  return s;
}

void damper_reset(Damper& d, const py::object& state) {
  if (state.is_none()) return d.reset();
  const Eigen::VectorXd s = vector_of(state, "state");
  if (s.size() != d.state_count())
    throw Error("Damper.reset: state has " + std::to_string(s.size()) + " values; the " + d.family() +
                " model has " + std::to_string(d.state_count()) + " (" + py::str(py::cast(d.state_names())).cast<std::string>() + ")");
  d.reset(s.data());
}

std::string fit_repr(const Fit& f) {
  return "<mrid.Fit " + f.record.model_family() + " of campaign '" + f.record.campaign_name + "'" +
         (f.path.empty() ? "" : " (" + f.path + ")") + ">";
}

}  // namespace

}  // namespace mrid::python

PYBIND11_MODULE(_mrid, m) {
  using mrid::Damper;
  using mrid::python::Fit;
  namespace mp = mrid::python;
  m.doc() = "mrid's compiled part; use the package mrid.";
  m.attr("__version__") = MRID_VERSION;
  // mrid's own errors (bad input, a missing file, an impossible option) carry its message.
  py::register_exception<mrid::Error>(m, "Error", PyExc_ValueError);

  py::class_<Fit>(m, "Fit", "A fitted damper model (what `mrid fit` writes as fit.json).")
      .def_property_readonly("family", [](const Fit& f) { return f.record.model_family(); },
                             "Model family: boucwen (the thesis model), boucwen-tanh, boucwen-power, tanh or spencer.")
      .def_property_readonly("campaign_name", [](const Fit& f) { return f.record.campaign_name; })
      .def_property_readonly("path", [](const Fit& f) { return f.path.empty() ? py::none() : py::cast(f.path); },
                             "The fit.json this fit was loaded from or last saved to (None before).")
      .def_property_readonly("converged", [](const Fit& f) { return f.record.all_converged(); })
      .def_property_readonly("warnings", [](const Fit& f) { return f.warnings; },
                             "What `mrid fit` warns of for this fit (conditioning, identifiability).")
      .def_property_readonly("parameters", &mp::parameters,
                             "The joint model's parameters: {name: {'unit', 'current_a', 'values'}}, the values at "
                             "the fitted runs' currents (ndarrays).")
      .def("parameters_at", [](const Fit& f, double current_a) {
             const Damper d(f.record);
             py::dict out;
             const std::vector<double> v = d.parameters(current_a);
             for (int j = 0; j < d.parameter_count(); ++j) out[py::str(d.parameter_names()[static_cast<std::size_t>(j)])] = v[static_cast<std::size_t>(j)];
             return out;
           }, py::arg("current_a"), "The joint model's parameters at a coil current [A]: {name: value}.")
      .def_property_readonly("record", [](const Fit& f) { return mp::json_value(mrid::to_json(f.record)); },
                             "The whole record as fit.json holds it (a dict).")
      .def_property_readonly("model", [](const Fit& f) { return mp::json_value(mrid::to_json(f.record)["model"]); },
                             "fit.json's 'model': the joint model's coefficients (ascending powers of current).")
      .def("brief_report", [](const Fit& f) { return f.record.family ? f.record.family->BriefReport() : f.record.summary.BriefReport(); },
           "The table `mrid fit` prints.")
      .def("save", &mp::save_fit, py::arg("path"),
           "Writes fit.json (to `path`, or into it when it is a folder), complete or not at all.")
      .def("_validate", &mp::validate_fit)
      .def("_tables", &mp::tables)
      .def("damper", [](const Fit& f) { return Damper(f.record); }, "The model as a Damper (step API).")
      .def("__repr__", &mp::fit_repr);

  py::class_<Damper>(m, "Damper",
                     "The identified damper driven sample by sample (reset, step) or along whole signals "
                     "(simulate); units mm, mm/s, A, s, N. The C++ mrid::Damper.")
      .def_property_readonly("family", &Damper::family)
      .def_property_readonly("parameter_names", &Damper::parameter_names)
      .def_property_readonly("parameter_units", &Damper::parameter_units)
      .def("parameters", [](const Damper& d, double current_a) {
             const std::vector<double> v = d.parameters(current_a);
             return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())));
           }, py::arg("current_a"), "Parameter values at a coil current, in parameter_names' order.")
      .def_property_readonly("current_range", [](const Damper& d) { return py::make_tuple(d.current_min_a(), d.current_max_a()); },
                             "The fitted currents' range (min, max) [A]; beyond it the model extrapolates.")
      .def_property_readonly("current_lag_per_s", &Damper::current_lag_per_s,
                             "The coil's lag eta behind the driver [1/s]; inf when the fit had no current channel.")
      .def_property_readonly("state_names", &Damper::state_names)
      .def("reset", &mp::damper_reset, py::arg("state") = py::none(),
           "The next step is a signal's first sample: from the rest state (state None, as `mrid validate` "
           "starts), or from state (state_names' values).")
      .def("step", &Damper::step, py::arg("x_mm"), py::arg("v_mm_s"), py::arg("current_a"), py::arg("dt_s"),
           "Advances over dt_s (ignored on the first sample after reset) to this sample; returns the force [N].")
      .def_property_readonly("state", &mp::damper_state, "The state after the last step (state_names' values).")
      .def_property_readonly("coil_current_a", &Damper::coil_current_a, "The current reaching the coil [A].")
      .def("simulate", &mp::simulate, py::arg("t"), py::arg("x"), py::arg("current"), py::arg("v") = py::none(),
           "A whole signal from rest: {'force_n', 'coil_current_a', and each state}: ndarrays.");

  m.def("_fit", &mp::fit_campaign_path);
  m.def("_fit_arrays", &mp::fit_arrays);
  m.def("_load_fit", &mp::load_fit);
}
