// CSV files: plain numeric tables with one header row (mrid's table exports,
// tidy rig traces) and real DAQ exports (a preamble, columns mrid does not
// use, a text column of events, ragged rows).
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace mrid {

struct CsvTable {
  std::vector<std::string> header;
  std::vector<Eigen::VectorXd> columns;  // one per header name, all the same length
  std::vector<long> row_lines;           // file line (1-based) of each data row, for messages
  // Filled by read_csv(file, options) only: the text columns asked for.
  std::vector<std::string> text_header;
  std::vector<std::vector<std::string>> text_columns;  // one per text_header name, one cell a row
  long header_line = 0;                                // file line (1-based) of the header row
  // The rate a DAQ preamble above the header states ("Sampling Rate:  1000"),
  // and its line; read_csv(file, options) only.
  std::optional<double> stated_sample_rate_hz;
  long stated_sample_rate_line = 0;
  std::string stated_sample_rate_text;  // that line, trimmed

  // Column by header name; throws mrid::Error naming `file` and the missing
  // column (and listing the ones present).
  const Eigen::VectorXd& column(const std::string& name, const std::filesystem::path& file) const;
  // Text column by name (read_csv(file, options) only); throws like column().
  const std::vector<std::string>& text_column(const std::string& name,
                                              const std::filesystem::path& file) const;
};

struct CsvReadOptions {
  std::vector<std::string> numeric;  // columns read as numbers: every row must hold a number
  std::vector<std::string> text;     // columns kept as text; a missing trailing cell is ""
  std::optional<long> header_row;    // 1-based file line of the header; detected when absent
};

// Reads a CSV file. Separators: ',' (also ';' or tab when the header uses them).
// Errors name the file, the line and the column: non-numeric cell, ragged row,
// empty file, duplicate header names.
CsvTable read_csv(const std::filesystem::path& file);

// Reads the wanted columns of a CSV file as a DAQ exports it. The header is
// line `header_row`, or else the first line holding every wanted name (lines
// before it are a preamble). Columns nobody asked for are ignored whatever
// they hold, rows may be ragged as long as the wanted numeric cells are there,
// a trailing separator (an empty last column) is accepted. The result's
// `header`/`columns` are the numeric columns in the order asked for, its
// `text_header`/`text_columns` the text ones. Errors name the file, the line
// and the column: no header found (listing the names looked for), a wanted
// name twice in the header, a missing, empty or non-numeric wanted cell.
CsvTable read_csv(const std::filesystem::path& file, const CsvReadOptions& options);

// Writes a CSV atomically; `precision` significant digits.
void write_csv(const std::filesystem::path& file, const std::vector<std::string>& header,
               const std::vector<Eigen::VectorXd>& columns, int precision = 10);

}  // namespace mrid
