// The text outputs of `mrid tables` (long CSVs, the C header, tables.json),
// composed in memory. Each grid value is converted to its shortest digits
// once (core/number_text.h) and every format is derived from them, so a
// table set of ~8·10^4 values costs one conversion per value, not one
// printf per value and file.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/number_text.h"
#include "tables/tables.h"

namespace mrid::table_text {

struct GridDigits {
  std::size_t rows = 0, cols = 0;
  std::vector<DecimalDigits> values;  // row-major like Grid
  const DecimalDigits& operator()(std::size_t r, std::size_t c) const { return values[r * cols + c]; }
};

struct TableDigits {
  GridDigits force_accel, force_decel, current_accel, current_decel;
  std::vector<DecimalDigits> velocity, current, force;  // the axes
};
// One grid's digits, and a TableDigits holding the axes' (its grids are the
// caller's to fill: write_tables converts them in parallel with other work).
GridDigits grid_digits(const Grid& g);
TableDigits axis_digits(const TableSet& t);

std::string forward_csv(const TableSet& t, const TableDigits& d, bool accelerating);
std::string inverse_csv(const TableSet& t, const TableDigits& d, bool accelerating);
std::string c_header(const TableSet& t, const TableDigits& d);

// tables.json: `meta` holds every key but "axes", "forward" and "inverse",
// which are written from the set. Layout as nlohmann's dump(1), except that
// an array of numbers (a grid row, an axis, a polynomial) is one line.
std::string tables_json(const TableSet& t, const TableDigits& d, const nlohmann::json& meta);

// The same layout for any JSON value (used for the meta part).
void json_text(std::string& out, const nlohmann::json& v, int depth);

}  // namespace mrid::table_text
