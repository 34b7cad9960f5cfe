// libFuzzer target: the CSV readers on arbitrary bytes. mrid::Error is the
// expected outcome for bad input; any other exception, crash, sanitizer report
// or broken invariant (abort) is a finding.
//
// read_csv(file) reads the whole table; read_csv(file, options) is run with the
// DAQ export's names (the seed corpus has them) and with names taken from the
// input's first line, so the fuzzer steers the header detection, the ragged
// rows and the text column; the events then go through split_acquisitions.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"
#include "fuzz_support.h"
#include "io/campaign.h"
#include "io/csv.h"

namespace {

void require(bool ok) {
  if (!ok) std::abort();
}

// Up to four cells of the input's first line, split at ',' and trimmed of
// blanks: names the header detection can find again further down.
std::vector<std::string> first_line_names(const uint8_t* data, size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  text = text.substr(0, text.find('\n'));
  std::vector<std::string> names;
  while (names.size() < 4) {
    const auto comma = text.find(',');
    std::string_view cell = text.substr(0, comma);
    while (!cell.empty() && (cell.front() == ' ' || cell.front() == '\r')) cell.remove_prefix(1);
    while (!cell.empty() && (cell.back() == ' ' || cell.back() == '\r')) cell.remove_suffix(1);
    if (!cell.empty()) names.emplace_back(cell);
    if (comma == std::string_view::npos) break;
    text.remove_prefix(comma + 1);
  }
  return names;
}

// The acquisitions tile the rows in order, none empty, within the column.
void check_acquisitions(const std::vector<std::string>& events) {
  size_t previous_end = 0;
  for (const auto& a : mrid::split_acquisitions(events)) {
    require(a.begin >= previous_end && a.begin < a.end && a.end <= events.size());
    previous_end = a.end;
  }
}

void read_with(const std::filesystem::path& file, const mrid::CsvReadOptions& options) {
  try {
    const mrid::CsvTable table = mrid::read_csv(file, options);
    require(table.columns.size() == options.numeric.size());
    require(table.text_columns.size() == options.text.size());
    for (const auto& name : options.numeric)
      require(table.column(name, file).size() == static_cast<Eigen::Index>(table.row_lines.size()));
    for (const auto& name : options.text) {
      const auto& events = table.text_column(name, file);
      require(events.size() == table.row_lines.size());
      check_acquisitions(events);
    }
    (void)table.text_column("\x01 not a column", file);
  } catch (const mrid::Error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto file = mrid::fuzz::write_input("input.csv", data, size);
  try {
    const mrid::CsvTable table = mrid::read_csv(file);
    // Exercise the lookup path too: every header name, plus one that is absent.
    for (const std::string& name : table.header) (void)table.column(name, file);
    (void)table.column("\x01 not a column", file);
  } catch (const mrid::Error&) {
  }
  read_with(file, {{"CHANNEL0", "CHANNEL1"}, {"Events"}, std::nullopt});
  read_with(file, {{"CHANNEL0", "CHANNEL1"}, {"Events"}, 7L});
  // Names from the first line: the last one as text, the others as numbers.
  auto names = first_line_names(data, size);
  if (!names.empty()) {
    mrid::CsvReadOptions options;
    options.text = {names.back()};
    names.pop_back();
    options.numeric = names;
    options.header_row = static_cast<long>(size % 3);  // 0: detect; 1: the first line; 2
    if (*options.header_row == 0) options.header_row.reset();
    read_with(file, options);
  }
  return 0;
}
