// The text outputs of `mrid tables` (long CSVs, the C header, tables.json),
// written into a TextSink as they are composed. Each value's text is derived
// from its shortest digits (core/number_text.h: one conversion, ~20 ns),
// not from a printf per value and file; a cell that repeats its
// predecessor bit for bit reuses its text.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/number_text.h"
#include "core/text_sink.h"
#include "tables/tables.h"

namespace mrid::table_text {

// The digits every file writes: the axes', and the forward grids' (row-major
// like Grid), which the three texts share; the inverse grids, mostly
// repeats, are converted as they are written.
struct TableDigits {
  std::vector<DecimalDigits> velocity, current, force;
  std::vector<DecimalDigits> force_accel, force_decel;
};
// The axes' digits (the forward grids' are the caller's to fill:
// write_tables converts them in parallel).
TableDigits axis_digits(const TableSet& t);
std::vector<DecimalDigits> grid_digits(const Grid& g);

void forward_csv(TextSink& out, const TableSet& t, const TableDigits& d, bool accelerating);
void inverse_csv(TextSink& out, const TableSet& t, const TableDigits& d, bool accelerating);
void c_header(TextSink& out, const TableSet& t, const TableDigits& d);

// tables.json: `meta` holds every key but "axes", "forward" and "inverse",
// which are written from the set. Layout as nlohmann's dump(1), except that
// an array of numbers (a grid row, an axis, a polynomial) is one line.
void tables_json(TextSink& out, const TableSet& t, const TableDigits& d, const nlohmann::json& meta);

// The same layout for any JSON value (used for the meta part).
void json_text(TextSink& out, const nlohmann::json& v, int depth);

}  // namespace mrid::table_text
