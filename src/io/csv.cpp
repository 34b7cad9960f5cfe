#include "io/csv.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string_view>

#include "core/atomic_file.h"
#include "core/error.h"

namespace mrid {
namespace {

struct Cell {
  std::string_view text;  // trimmed
  long column;            // 1-based character column of the cell's first character
};

std::string_view trimmed(std::string_view s, long& leading) {
  const auto is_space = [](char c) { return c == ' ' || c == '\t'; };
  leading = 0;
  while (!s.empty() && is_space(s.front())) {
    s.remove_prefix(1);
    ++leading;
  }
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

// Splits one line at `separator`; each cell is trimmed of surrounding blanks.
std::vector<Cell> split_cells(std::string_view line, char separator) {
  std::vector<Cell> cells;
  long start = 0;
  while (true) {
    const auto end = line.find(separator, static_cast<size_t>(start));
    const auto raw = line.substr(static_cast<size_t>(start),
                                 end == std::string_view::npos ? std::string_view::npos
                                                               : end - static_cast<size_t>(start));
    long leading = 0;
    const auto text = trimmed(raw, leading);
    cells.push_back({text, start + leading + 1});
    if (end == std::string_view::npos) break;
    start = static_cast<long>(end) + 1;
  }
  return cells;
}

std::string_view without_quotes(std::string_view s) {
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') return s.substr(1, s.size() - 2);
  return s;
}

// ',' unless the header uses ';' or tabs instead (European spreadsheets, tab exports).
char detect_separator(std::string_view header) {
  if (header.find(',') != std::string_view::npos) return ',';
  if (header.find(';') != std::string_view::npos) return ';';
  if (header.find('\t') != std::string_view::npos) return '\t';
  return ',';
}

// Blank lines and lines whose first non-blank character is '#' carry no data:
// rigs' export tools put acquisition notes at the top as '#' comments.
bool carries_no_data(std::string_view line) {
  long leading = 0;
  const auto text = trimmed(line, leading);
  return text.empty() || text.front() == '#';
}

std::string read_whole_file(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) throw Error(file.string() + ": no such file");
  if (std::filesystem::is_directory(file, ec))
    throw Error(file.string() + ": is a folder, expected a CSV file");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": cannot open for reading");
  std::ostringstream content;
  content << in.rdbuf();
  if (in.bad()) throw Error(file.string() + ": read error");
  std::string text = content.str();
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);  // UTF-8 byte-order mark (Excel)
  return text;
}

// Splits into lines, accepting both LF and CRLF endings.
std::vector<std::string_view> split_lines(std::string_view text) {
  std::vector<std::string_view> lines;
  size_t start = 0;
  while (start < text.size()) {
    auto end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    auto line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    start = end + 1;
  }
  return lines;
}

std::string location(const std::filesystem::path& file, long line, long column) {
  return file.string() + ":" + std::to_string(line) + ":" + std::to_string(column);
}

std::vector<std::string> parse_header(const std::filesystem::path& file, long line_number,
                                      std::string_view line, char separator) {
  std::vector<std::string> header;
  std::map<std::string, size_t> first_seen;
  for (const auto& cell : split_cells(line, separator)) {
    std::string name(without_quotes(cell.text));
    if (name.empty())
      throw Error(location(file, line_number, cell.column) + ": empty column name in header (column " +
                  std::to_string(header.size() + 1) + ")");
    if (const auto it = first_seen.find(name); it != first_seen.end())
      throw Error(location(file, line_number, cell.column) + ": duplicate column name '" + name +
                  "' (also column " + std::to_string(it->second + 1) + ")");
    first_seen.emplace(name, header.size());
    header.push_back(std::move(name));
  }
  return header;
}

double parse_cell(const std::filesystem::path& file, long line_number, const Cell& cell,
                  const std::string& column_name) {
  const auto where = [&] { return location(file, line_number, cell.column); };
  if (cell.text.empty()) throw Error(where() + ": empty cell in column '" + column_name + "'");
  std::string_view text = without_quotes(cell.text);  // some exporters quote every cell
  if (text.size() > 1 && text.front() == '+') text.remove_prefix(1);  // from_chars rejects '+'
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec == std::errc::result_out_of_range)
    throw Error(where() + ": value '" + std::string(cell.text) + "' in column '" + column_name +
                "' is out of the double range");
  if (ec != std::errc() || end != text.data() + text.size())
    throw Error(where() + ": non-numeric cell '" + std::string(cell.text) + "' in column '" +
                column_name + "'");
  // A NaN or infinity in a trace is a dropped sample or an overflowed channel;
  // no later stage can use it, so it is reported where the user can find it.
  if (!std::isfinite(value))
    throw Error(where() + ": non-finite value '" + std::string(cell.text) + "' in column '" +
                column_name + "'");
  return value;
}

void check_columns_writable(const std::filesystem::path& file, const std::vector<std::string>& header,
                            const std::vector<Eigen::VectorXd>& columns) {
  if (header.size() != columns.size())
    throw Error(file.string() + ": " + std::to_string(header.size()) + " header names for " +
                std::to_string(columns.size()) + " columns");
  for (size_t c = 0; c < header.size(); ++c) {
    if (header[c].empty() || header[c].find_first_of(",;\t\r\n\"") != std::string::npos)
      throw Error(file.string() + ": column name '" + header[c] +
                  "' is empty or contains a separator, quote or line break");
    if (columns[c].size() != columns[0].size())
      throw Error(file.string() + ": column '" + header[c] + "' has " +
                  std::to_string(columns[c].size()) + " values, column '" + header[0] + "' has " +
                  std::to_string(columns[0].size()));
  }
}

// Locale-independent shortest-form output; NaN and infinities are spelled the
// way MATLAB's readmatrix and pandas read them.
std::string format_value(double value, int precision) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "Inf" : "-Inf";
  char buffer[64];
  const auto result =
      std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::general, precision);
  return std::string(buffer, result.ptr);
}

}  // namespace

const Eigen::VectorXd& CsvTable::column(const std::string& name,
                                        const std::filesystem::path& file) const {
  for (size_t c = 0; c < header.size(); ++c)
    if (header[c] == name) return columns[c];
  std::string present;
  bool header_looks_numeric = !header.empty();
  for (const auto& h : header) {
    present += (present.empty() ? "'" : ", '") + h + "'";
    double ignored = 0.0;
    const auto [end, ec] = std::from_chars(h.data(), h.data() + h.size(), ignored);
    header_looks_numeric = header_looks_numeric && ec == std::errc() && end == h.data() + h.size();
  }
  throw Error(file.string() + ": no column '" + name + "'; the header has " + present +
              (header_looks_numeric ? " (the first row is numeric: is the header row missing?)" : ""));
}

CsvTable read_csv(const std::filesystem::path& file) {
  const std::string text = read_whole_file(file);
  const auto lines = split_lines(text);
  size_t index = 0;
  while (index < lines.size() && carries_no_data(lines[index])) ++index;
  if (index == lines.size())
    throw Error(file.string() + ": file is empty (expected a header row, then numeric rows)");

  const long header_line = static_cast<long>(index) + 1;
  const char separator = detect_separator(lines[index]);
  CsvTable table;
  table.header = parse_header(file, header_line, lines[index], separator);
  const size_t width = table.header.size();

  std::vector<std::vector<double>> values(width);
  for (++index; index < lines.size(); ++index) {
    if (carries_no_data(lines[index])) continue;
    const long line_number = static_cast<long>(index) + 1;
    const auto cells = split_cells(lines[index], separator);
    if (cells.size() != width)
      throw Error(file.string() + ":" + std::to_string(line_number) + ": " +
                  std::to_string(cells.size()) + " cells, header has " + std::to_string(width));
    for (size_t c = 0; c < width; ++c)
      values[c].push_back(parse_cell(file, line_number, cells[c], table.header[c]));
    table.row_lines.push_back(line_number);
  }
  for (auto& column : values)
    table.columns.push_back(Eigen::Map<const Eigen::VectorXd>(column.data(),
                                                              static_cast<Eigen::Index>(column.size())));
  return table;
}

void write_csv(const std::filesystem::path& file, const std::vector<std::string>& header,
               const std::vector<Eigen::VectorXd>& columns, int precision) {
  check_columns_writable(file, header, columns);
  if (precision < 1 || precision > 17)
    throw Error(file.string() + ": CSV precision " + std::to_string(precision) +
                " is outside 1..17 significant digits");
  write_text_atomically(file, [&](std::ostream& out) {
    for (size_t c = 0; c < header.size(); ++c) out << (c ? "," : "") << header[c];
    out << '\n';
    const Eigen::Index rows = columns.empty() ? 0 : columns[0].size();
    for (Eigen::Index r = 0; r < rows; ++r) {
      for (size_t c = 0; c < columns.size(); ++c)
        out << (c ? "," : "") << format_value(columns[c][r], precision);
      out << '\n';
    }
  });
}

}  // namespace mrid
