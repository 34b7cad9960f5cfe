#include "io/csv.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <optional>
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

// Where the cell starting at `start` ends: at the next separator, except that a
// cell opening with '"' runs to its closing quote first, so a quoted name may
// hold the separator ("Force, N"). "" inside quotes is an escaped quote.
size_t cell_end(std::string_view line, size_t start, char separator) {
  size_t i = start;
  while (i < line.size() && (line[i] == ' ' || (line[i] == '\t' && separator != '\t'))) ++i;
  if (i < line.size() && line[i] == '"') {
    size_t close = i + 1;
    while ((close = line.find('"', close)) != std::string_view::npos && close + 1 < line.size() &&
           line[close + 1] == '"')
      close += 2;
    if (close != std::string_view::npos) return line.find(separator, close + 1);
  }
  return line.find(separator, start);
}

// Splits one line at `separator` into `cells`, which is reused from line to
// line (no allocation per row); each cell is trimmed of surrounding blanks.
void split_cells(std::string_view line, char separator, std::vector<Cell>& cells) {
  cells.clear();
  size_t start = 0;
  while (true) {
    const auto end = cell_end(line, start, separator);
    const auto raw = line.substr(start, end == std::string_view::npos ? std::string_view::npos
                                                                      : end - start);
    long leading = 0;
    const auto text = trimmed(raw, leading);
    cells.push_back({text, static_cast<long>(start) + leading + 1});
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
}

std::vector<Cell> split_cells(std::string_view line, char separator) {
  std::vector<Cell> cells;
  split_cells(line, separator, cells);
  return cells;
}

std::string_view without_quotes(std::string_view s) {
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') return s.substr(1, s.size() - 2);
  return s;
}

// A header name or text cell as written: outer quotes removed, "" unescaped.
std::string unquoted(std::string_view cell) {
  const bool quoted = cell.size() >= 2 && cell.front() == '"' && cell.back() == '"';
  std::string out(without_quotes(cell));
  if (quoted)
    for (size_t at = out.find("\"\""); at != std::string::npos; at = out.find("\"\"", at + 1))
      out.erase(at, 1);
  return out;
}

// ',' unless the header uses ';' or tabs instead (European spreadsheets, tab
// exports). Quoted names do not count: "Force, N" in a ';' file is one name.
char detect_separator(std::string_view header) {
  bool comma = false, semicolon = false, tab = false, quoted = false;
  for (const char c : header) {
    if (c == '"') quoted = !quoted;
    if (quoted) continue;
    comma = comma || c == ',';
    semicolon = semicolon || c == ';';
    tab = tab || c == '\t';
  }
  if (comma) return ',';
  if (semicolon) return ';';
  if (tab) return '\t';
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
  // One read into a buffer of the file's size: DAQ exports run to megabytes.
  const auto size = std::filesystem::file_size(file, ec);
  if (ec) throw Error(file.string() + ": cannot read its size: " + ec.message());
  std::string text(static_cast<size_t>(size), '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<size_t>(in.gcount()));
  if (in.bad()) throw Error(file.string() + ": read error");
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);  // UTF-8 byte-order mark (Excel)
  return text;
}

// Splits into lines, accepting both LF and CRLF endings.
std::vector<std::string_view> split_lines(std::string_view text) {
  std::vector<std::string_view> lines;
  lines.reserve(static_cast<size_t>(std::count(text.begin(), text.end(), '\n')) + 1);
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


// ---- read_csv(file, options): DAQ exports ----

std::string quoted_list(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "'" : ", '") + n + "'";
  return out;
}

// The numeric names, then the text names, each once.
std::vector<std::string> wanted_names(const CsvReadOptions& options) {
  std::vector<std::string> names;
  for (const auto* list : {&options.numeric, &options.text})
    for (const auto& n : *list)
      if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  return names;
}

struct HeaderRow {
  size_t index = 0;  // into the file's lines
  char separator = ',';
  std::vector<Cell> cells;
  std::vector<std::string> names;  // unquoted, one per cell (empty names kept: they are ignored)
};

HeaderRow header_row_at(std::string_view line, size_t index) {
  HeaderRow h;
  h.index = index;
  h.separator = detect_separator(line);
  split_cells(line, h.separator, h.cells);
  for (const auto& cell : h.cells) h.names.push_back(unquoted(cell.text));
  return h;
}

std::vector<std::string> missing_names(const HeaderRow& h, const std::vector<std::string>& wanted) {
  std::vector<std::string> missing;
  for (const auto& name : wanted)
    if (std::find(h.names.begin(), h.names.end(), name) == h.names.end()) missing.push_back(name);
  return missing;
}

std::vector<std::string> present_names(const HeaderRow& h) {
  std::vector<std::string> present;
  for (const auto& name : h.names)
    if (!name.empty()) present.push_back(name);
  return present;
}

// The header is the first line holding every wanted name: DAQ software writes
// a preamble of settings ("Sampling Rate:  1000") above it. When no line does,
// the line holding the most of them is named, as it is probably the header
// with a misspelt name.
HeaderRow find_header(const std::filesystem::path& file, const std::vector<std::string_view>& lines,
                      const std::vector<std::string>& wanted) {
  std::optional<HeaderRow> closest;
  size_t closest_missing = wanted.size();
  for (size_t i = 0; i < lines.size(); ++i) {
    if (carries_no_data(lines[i])) continue;
    HeaderRow h = header_row_at(lines[i], i);
    const auto missing = missing_names(h, wanted).size();
    if (missing == 0) return h;
    if (missing < closest_missing) {
      closest_missing = missing;
      closest = std::move(h);
    }
  }
  std::string message = file.string() + ": no header row names all of the columns " +
                        quoted_list(wanted);
  if (closest)
    message += "; the closest is line " + std::to_string(closest->index + 1) +
               ", which has no column " + quoted_list(missing_names(*closest, wanted)) +
               " (it has " + quoted_list(present_names(*closest)) + ")";
  throw Error(message + " (fix the names in [columns], or point at the header with [csv] header_row = N)");
}

HeaderRow given_header(const std::filesystem::path& file, const std::vector<std::string_view>& lines,
                       long header_row, const std::vector<std::string>& wanted) {
  const std::string where = file.string() + ":" + std::to_string(header_row);
  if (header_row < 1 || static_cast<size_t>(header_row) > lines.size())
    throw Error(file.string() + ": [csv] header_row = " + std::to_string(header_row) +
                " but the file has " + std::to_string(lines.size()) + " lines");
  const size_t index = static_cast<size_t>(header_row - 1);
  if (carries_no_data(lines[index]))
    throw Error(where + ": [csv] header_row = " + std::to_string(header_row) +
                " is a blank or comment line");
  HeaderRow h = header_row_at(lines[index], index);
  if (const auto missing = missing_names(h, wanted); !missing.empty())
    throw Error(where + ": the header row ([csv] header_row = " + std::to_string(header_row) +
                ") has no column " + quoted_list(missing) + "; it has " + quoted_list(present_names(h)));
  return h;
}

// Position of `name` in the header; a wanted name there twice is ambiguous.
size_t position_of(const std::filesystem::path& file, const HeaderRow& h, const std::string& name) {
  const auto first = std::find(h.names.begin(), h.names.end(), name);
  const auto again = std::find(first + 1, h.names.end(), name);
  const auto at = static_cast<size_t>(first - h.names.begin());
  if (again != h.names.end()) {
    const auto second = static_cast<size_t>(again - h.names.begin());
    throw Error(location(file, static_cast<long>(h.index) + 1, h.cells[second].column) +
                ": column name '" + name + "' appears twice in the header (columns " +
                std::to_string(at + 1) + " and " + std::to_string(second + 1) +
                "); cannot tell which one to read");
  }
  return at;
}

[[noreturn]] void fail_short_row(const std::filesystem::path& file, long line_number,
                                 std::string_view line, size_t cells, const HeaderRow& h,
                                 size_t position) {
  throw Error(location(file, line_number, static_cast<long>(line.size()) + 1) + ": " +
              std::to_string(cells) + " cells, header has " + std::to_string(h.names.size()) +
              ": no cell for column '" + h.names[position] + "' (column " +
              std::to_string(position + 1) + " of the header on line " +
              std::to_string(h.index + 1) + ")");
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

const std::vector<std::string>& CsvTable::text_column(const std::string& name,
                                                      const std::filesystem::path& file) const {
  for (size_t c = 0; c < text_header.size(); ++c)
    if (text_header[c] == name) return text_columns[c];
  throw Error(file.string() + ": no text column '" + name + "' was read (text columns: " +
              (text_header.empty() ? std::string("none") : quoted_list(text_header)) + ")");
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

namespace {

// "Sampling Rate:  1000" (or "Sample Rate: …") in the lines above the header,
// as DAQ software writes its settings.
void read_stated_sample_rate(const std::vector<std::string_view>& lines, size_t header_index, CsvTable& table) {
  for (size_t i = 0; i < header_index && i < lines.size(); ++i) {
    long leading = 0;
    const std::string_view line = trimmed(lines[i], leading);
    for (std::string_view key : {"Sampling Rate:", "Sample Rate:"}) {
      if (line.substr(0, key.size()) != key) continue;
      const std::string value(line.substr(key.size()));
      char* end = nullptr;
      const double rate = std::strtod(value.c_str(), &end);
      // Only a plain number of Hz: "1 kHz" or "1,000" is not read as 1.
      std::string unit = value.substr(static_cast<std::size_t>(end - value.c_str()));
      unit.erase(std::remove_if(unit.begin(), unit.end(), [](unsigned char c) { return std::isspace(c); }),
                 unit.end());
      for (char& c : unit) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      if (end != value.c_str() && std::isfinite(rate) && rate > 0 && (unit.empty() || unit == "hz" || unit == "s/s")) {
        table.stated_sample_rate_hz = rate;
        table.stated_sample_rate_line = static_cast<long>(i) + 1;
        table.stated_sample_rate_text = std::string(line);
      }
      return;
    }
  }
}

}  // namespace

CsvTable read_csv(const std::filesystem::path& file, const CsvReadOptions& options) {
  const std::string text = read_whole_file(file);
  const auto lines = split_lines(text);
  const auto wanted = wanted_names(options);
  const HeaderRow h = options.header_row ? given_header(file, lines, *options.header_row, wanted)
                                         : find_header(file, lines, wanted);
  CsvTable table;
  table.header_line = static_cast<long>(h.index) + 1;
  read_stated_sample_rate(lines, h.index, table);
  std::vector<size_t> numeric_at, text_at;
  for (const auto& name : options.numeric) {
    numeric_at.push_back(position_of(file, h, name));
    table.header.push_back(name);
  }
  for (const auto& name : options.text) {
    text_at.push_back(position_of(file, h, name));
    table.text_header.push_back(name);
  }
  std::vector<std::vector<double>> values(numeric_at.size());
  for (auto& v : values) v.reserve(lines.size() - h.index);
  table.text_columns.resize(text_at.size());
  for (auto& t : table.text_columns) t.reserve(lines.size() - h.index);
  table.row_lines.reserve(lines.size() - h.index);
  std::vector<Cell> cells;
  for (size_t index = h.index + 1; index < lines.size(); ++index) {
    if (carries_no_data(lines[index])) continue;
    const long line_number = static_cast<long>(index) + 1;
    split_cells(lines[index], h.separator, cells);
    for (size_t c = 0; c < numeric_at.size(); ++c) {
      if (numeric_at[c] >= cells.size())
        fail_short_row(file, line_number, lines[index], cells.size(), h, numeric_at[c]);
      values[c].push_back(parse_cell(file, line_number, cells[numeric_at[c]], options.numeric[c]));
    }
    for (size_t c = 0; c < text_at.size(); ++c)
      table.text_columns[c].push_back(text_at[c] < cells.size() ? unquoted(cells[text_at[c]].text)
                                                                : std::string());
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
