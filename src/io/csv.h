// Plain numeric CSV with one header row: the other rigs' traces and mrid's
// table exports.
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

namespace mrid {

struct CsvTable {
  std::vector<std::string> header;
  std::vector<Eigen::VectorXd> columns;  // one per header name, all the same length
  std::vector<long> row_lines;           // file line (1-based) of each data row, for messages

  // Column by header name; throws mrid::Error naming `file` and the missing
  // column (and listing the ones present).
  const Eigen::VectorXd& column(const std::string& name, const std::filesystem::path& file) const;
};

// Reads a CSV file. Separators: ',' (also ';' or tab when the header uses them).
// Errors name the file, the line and the column: non-numeric cell, ragged row,
// empty file, duplicate header names.
CsvTable read_csv(const std::filesystem::path& file);

// Writes a CSV atomically; `precision` significant digits.
void write_csv(const std::filesystem::path& file, const std::vector<std::string>& header,
               const std::vector<Eigen::VectorXd>& columns, int precision = 10);

}  // namespace mrid
