// `mrid tables FIT_JSON -o DIR`: lookup tables from a fit.json.
#include <iostream>
#include <string>

#include "cli/commands.h"
#include "cli/fit_json_arg.h"
#include "cli/table_flags.h"
#include "core/error.h"
#include "core/format.h"
#include "fit/fit_json.h"
#include "tables/tables.h"

namespace mrid::cli {

namespace {

struct TablesArgs {
  std::string fit_json;
  std::string out_dir;
  TableFlags flags;
};

std::string percent(double fraction) {
  return fmt::format("{:.1f} %", 100.0 * fraction);
}

void run_tables(TablesArgs args) {
  const FitRecord record = read_fit_record(args.fit_json);
  const TableOptions options = table_options(record, args.flags, args.fit_json);
  const TableSet tables = build_tables(record, options);
  TableProvenance provenance;
  provenance.fit_json = args.fit_json;
  provenance.model = table_model_json(record);
  provenance.options = options;
  if (options.force_from_forward) provenance.options.force_n = forward_force_axis(tables, *options.force_from_forward);
  provenance.stroke = *options.stroke;
  provenance.axes_from = args.flags.axes.thesis_grid ? "thesis grid" : "fit";
  write_tables(args.out_dir, tables, provenance);
  std::cout << "mrid tables: wrote " << table_file_names().size() << " files to " << args.out_dir
            << " (source " << tables.source << "; forward " << tables.current_a.size() << " x "
            << tables.velocity_mm_s.size() << ", inverse " << tables.velocity_mm_s.size() << " x "
            << tables.force_n.size() << ")\n"
            << "  axes: velocity " << tables.velocity_mm_s.front() << " … " << tables.velocity_mm_s.back()
            << " mm/s, current " << tables.current_a.front() << " … " << tables.current_a.back()
            << " A, force " << tables.force_n.front() << " … " << tables.force_n.back() << " N ("
            << provenance.axes_from << ")\n"
            << "  saturated inverse cells: " << percent(saturated_fraction(tables)) << " (accelerating "
            << percent(saturated_fraction(tables.current_accel_saturation)) << ", decelerating "
            << percent(saturated_fraction(tables.current_decel_saturation)) << ")\n";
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
  add_table_flags(cmd, args->flags);
  cmd->add_option("--stroke", args->flags.stroke,
                  "stroke FREQUENCY_HZ,AMPLITUDE_MM of the tables (default: the campaign's; "
                  "required when it holds several)");
  cmd->callback([args] { run_tables(*args); });
}

}  // namespace mrid::cli
