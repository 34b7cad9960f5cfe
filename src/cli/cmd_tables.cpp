// `mrid tables FIT_JSON -o DIR`: lookup tables from a fit.json.
#include <iostream>
#include <string>

#include "cli/commands.h"
#include "cli/fit_json_arg.h"
#include "cli/stroke_flag.h"
#include "core/error.h"
#include "fit/fit_json.h"
#include "tables/tables.h"

namespace mrid::cli {

namespace {

struct TablesArgs {
  std::string fit_json;
  std::string out_dir;
  std::string stroke;  // "F,X"
  TableOptions options;
};

void add_axis_flags(CLI::App* cmd, const std::string& flag, const std::string& quantity,
                    const std::string& unit, AxisRange& axis) {
  const std::string u = " [" + unit + "]";
  cmd->add_option("--" + flag + "-min", axis.min, "lowest " + quantity + " of the grid" + u)
      ->capture_default_str();
  cmd->add_option("--" + flag + "-max", axis.max, "highest " + quantity + " of the grid" + u)
      ->capture_default_str();
  cmd->add_option("--" + flag + "-step", axis.step, quantity + " step of the grid" + u)
      ->capture_default_str();
}

std::size_t count_saturated(const FlagGrid<std::uint8_t>& g) {
  std::size_t n = 0;
  for (auto s : g.values) n += s != kAchieved;
  return n;
}

void run_tables(TablesArgs args) {
  if (!args.stroke.empty()) args.options.stroke = parse_stroke(args.stroke);
  const FitRecord record = read_fit_record(args.fit_json);
  args.options.stroke = table_stroke(record, args.options, args.fit_json);
  const TableSet tables = build_tables(record, args.options);
  TableProvenance provenance;
  provenance.fit_json = args.fit_json;
  provenance.model = table_model_json(record);
  provenance.options = args.options;
  provenance.stroke = *args.options.stroke;
  write_tables(args.out_dir, tables, provenance);
  std::cout << "mrid tables: wrote " << table_file_names().size() << " files to " << args.out_dir
            << " (source " << tables.source << "; forward " << tables.current_a.size() << " x "
            << tables.velocity_mm_s.size() << ", inverse " << tables.velocity_mm_s.size() << " x "
            << tables.force_n.size() << "; saturated inverse cells: accelerating "
            << count_saturated(tables.current_accel_saturation) << ", decelerating "
            << count_saturated(tables.current_decel_saturation) << ")\n";
}

}  // namespace

void add_tables_command(CLI::App& app) {
  auto args = std::make_shared<TablesArgs>();
  CLI::App* cmd = app.add_subcommand(
      "tables", "Forward F(I, v) and inverse I(v, F) lookup tables from a fit.json");
  cmd->add_option("FIT_JSON", args->fit_json, "fit.json written by `mrid fit`, or its output folder")
      ->required()
      ->transform(fit_json_path());
  cmd->add_option("-o,--output", args->out_dir, "output folder")->required();
  add_axis_flags(cmd, "v", "velocity", "mm/s", args->options.velocity_mm_s);
  add_axis_flags(cmd, "i", "current", "A", args->options.current_a);
  add_axis_flags(cmd, "f", "force demand", "N", args->options.force_n);
  cmd->add_option("--stroke", args->stroke,
                  "stroke FREQUENCY_HZ,AMPLITUDE_MM of the tables (default: the campaign's; "
                  "required when it holds several)");
  cmd->add_flag("--from-data", args->options.from_data,
                "forward grids from the measured, conditioned runs instead of the model");
  cmd->callback([args] { run_tables(*args); });
}

}  // namespace mrid::cli
