// CSV traces and table exports: parsing details, round trips, every error path.
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "io/csv.h"
#include "test_io_support.h"

using Catch::Matchers::Contains;
using mrid::testing::error_of;
using mrid::testing::TempDir;
using mrid::testing::write_file;
namespace fs = std::filesystem;

namespace {

const fs::path kDataDir = fs::path(MRID_SOURCE_DIR) / "tests" / "data" / "io";

Eigen::VectorXd vec(std::initializer_list<double> values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double x : values) v[i++] = x;
  return v;
}

}  // namespace

TEST_CASE("a rig export with comments, blank lines, spaces and '+' signs is read", "[io][csv]") {
  const auto file = kDataDir / "rig_export.csv";
  const auto table = mrid::read_csv(file);
  CHECK(table.header == std::vector<std::string>{"time", "disp_mm", "force_kN"});
  // Decimal text is parsed to the nearest double, exactly like the literals.
  CHECK(table.column("time", file) == vec({0.0, 0.001, 0.002}));
  CHECK(table.column("disp_mm", file) == vec({0.0, 0.25, 0.5}));
  CHECK(table.column("force_kN", file) == vec({-1.5, 0.1, 2.5}));
  CHECK(table.row_lines == std::vector<long>{4, 6, 8});
}

TEST_CASE("CRLF line endings, a byte-order mark and no trailing newline are accepted", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "crlf.csv";
  const std::string ending = GENERATE(std::string("\r\n"), std::string(""));
  write_file(file, "\xEF\xBB\xBFx,y\r\n1,2\r\n3,4" + ending);
  const auto table = mrid::read_csv(file);
  CHECK(table.header == std::vector<std::string>{"x", "y"});
  CHECK(table.column("y", file) == vec({2, 4}));
}

TEST_CASE("semicolon and tab separators are detected from the header", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "sep.csv";
  const std::string separator = GENERATE(std::string(";"), std::string("\t"));
  write_file(file, "a" + separator + "b\n1.5" + separator + "-2\n");
  const auto table = mrid::read_csv(file);
  CHECK(table.header == std::vector<std::string>{"a", "b"});
  CHECK(table.column("b", file) == vec({-2}));
}

TEST_CASE("quoted header names and cells are unquoted", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "quoted.csv";
  write_file(file, "\"time\",\"force\"\n\"0.5\",\"3\"\n");
  const auto table = mrid::read_csv(file);
  CHECK(table.column("force", file) == vec({3}));
}

TEST_CASE("write_csv then read_csv round-trips", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "table.csv";
  const Eigen::VectorXd velocity = vec({-96, -0.1, 0.30000000000000004, 1e-12, 99});
  const Eigen::VectorXd force = vec({-540.123456789012, 1.0 / 3.0, 2e300, -0.0, 480});
  SECTION("17 digits reproduce every double exactly") {
    mrid::write_csv(file, {"velocity_mm_s", "force_n"}, {velocity, force}, 17);
    const auto table = mrid::read_csv(file);
    CHECK(table.column("velocity_mm_s", file) == velocity);
    CHECK(table.column("force_n", file) == force);
  }
  SECTION("the default 10 digits are within half a unit in the 10th digit") {
    mrid::write_csv(file, {"velocity_mm_s", "force_n"}, {velocity, force});
    const auto table = mrid::read_csv(file);
    const auto& back = table.column("force_n", file);
    for (Eigen::Index i = 0; i < force.size(); ++i)
      CHECK(std::abs(back[i] - force[i]) <= 5e-10 * std::abs(force[i]));
  }
  CHECK(mrid::testing::read_file(file).rfind("velocity_mm_s,force_n\n", 0) == 0);
  CHECK(mrid::testing::files_in(dir.path()) == std::vector<std::string>{"table.csv"});
}

TEST_CASE("write_csv spells non-finite values the MATLAB way", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "nan.csv";
  const double inf = std::numeric_limits<double>::infinity();
  mrid::write_csv(file, {"i"}, {vec({std::nan(""), inf, -inf})});
  CHECK(mrid::testing::read_file(file) == "i\nNaN\nInf\n-Inf\n");
}

TEST_CASE("write_csv rejects inconsistent input naming the file", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "bad.csv";
  CHECK_THAT(error_of([&] { mrid::write_csv(file, {"a", "b"}, {vec({1, 2}), vec({1})}); }),
             Contains(file.string()) && Contains("column 'b' has 1 values") &&
                 Contains("column 'a' has 2"));
  CHECK_THAT(error_of([&] { mrid::write_csv(file, {"a"}, {vec({1}), vec({1})}); }),
             Contains(file.string()) && Contains("1 header names for 2 columns"));
  CHECK_THAT(error_of([&] { mrid::write_csv(file, {"a,b"}, {vec({1})}); }),
             Contains(file.string()) && Contains("'a,b'"));
  CHECK(mrid::testing::files_in(dir.path()).empty());
}

TEST_CASE("malformed CSV files are reported with file, line and column", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "run.csv";
  std::string content;
  std::vector<std::string> expected;
  SECTION("non-numeric cell") {
    content = "time,disp,force,temp\n0,1,2,3\n0.1,1, abc,3\n";
    expected = {file.string() + ":3:8: non-numeric cell 'abc' in column 'force'"};
  }
  SECTION("number followed by junk") {
    content = "time,force\n0,12.5N\n";
    expected = {file.string() + ":2:3: non-numeric cell '12.5N' in column 'force'"};
  }
  SECTION("decimal comma") {
    content = "time;force\n0;1,5\n";
    expected = {file.string() + ":2:3: non-numeric cell '1,5' in column 'force'"};
  }
  SECTION("NaN cell") {
    content = "time,force\n0,1\n1,NaN\n";
    expected = {file.string() + ":3:3: non-finite value 'NaN' in column 'force'"};
  }
  SECTION("infinite cell") {
    content = "time,force\n0,-inf\n";
    expected = {file.string() + ":2:3: non-finite value '-inf'"};
  }
  SECTION("empty cell") {
    content = "time,force\n0,\n";
    expected = {file.string() + ":2:3: empty cell in column 'force'"};
  }
  SECTION("ragged row, too few cells") {
    content = "a,b,c,d\n1,2,3,4\n1,2,3\n";
    expected = {file.string() + ":3: 3 cells, header has 4"};
  }
  SECTION("ragged row, too many cells, after comment lines") {
    content = "# note\na,b\n# another\n1,2,3\n";
    expected = {file.string() + ":4: 3 cells, header has 2"};
  }
  SECTION("empty file") {
    content = "";
    expected = {file.string(), "file is empty"};
  }
  SECTION("only comments and blank lines") {
    content = "# nothing here\n\n   \n";
    expected = {file.string(), "file is empty"};
  }
  SECTION("duplicate header names") {
    content = "force,time,force\n1,2,3\n";
    expected = {file.string() + ":1:12: duplicate column name 'force' (also column 1)"};
  }
  SECTION("empty header name") {
    content = "time,,force\n1,2,3\n";
    expected = {file.string() + ":1:6: empty column name"};
  }
  write_file(file, content);
  const auto message = error_of([&] { mrid::read_csv(file); });
  for (const auto& part : expected) CHECK_THAT(message, Contains(part));
}

TEST_CASE("a missing CSV file or column is reported naming it", "[io][csv]") {
  TempDir dir;
  const auto missing = dir / "nope.csv";
  CHECK_THAT(error_of([&] { mrid::read_csv(missing); }),
             Contains(missing.string()) && Contains("no such file"));
  const auto file = dir / "run.csv";
  write_file(file, "time,C1V\n0,1\n");
  const auto table = mrid::read_csv(file);
  CHECK_THAT(error_of([&] { table.column("C2V", file); }),
             Contains(file.string()) && Contains("no column 'C2V'") &&
                 Contains("'time', 'C1V'"));
}

TEST_CASE("a CSV without a header row gets a hint", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "noheader.csv";
  write_file(file, "0,1.5\n1,2.5\n");
  const auto table = mrid::read_csv(file);
  CHECK_THAT(error_of([&] { table.column("force", file); }),
             Contains(file.string()) && Contains("header row missing"));
}

TEST_CASE("a header-only CSV has empty columns", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "header.csv";
  write_file(file, "a,b\n");
  const auto table = mrid::read_csv(file);
  REQUIRE(table.columns.size() == 2);
  CHECK(table.columns[0].size() == 0);
}

// ---- read_csv(file, options): real DAQ exports ----

namespace {

// The DAQ software's export: a preamble, a date column mrid does not use, an
// events column whose cell only event rows carry (4 cells otherwise), CRLF.
const std::string kDaqExport =
    "Header Size:  7\r\n"
    "Version:  2\r\n"
    "Sampling Interval:  0.001\r\n"
    "Sampling Rate:  1000\r\n"
    "Sample Count:  4\r\n"
    "Device Serial Number:  0\r\n"
    "Sample Number, Date/Time, CHANNEL0, CHANNEL1, Events\r\n"
    "         1,   05/13/2022 05:00:29.714 PM, -2.9934, 0.0504, DAQ Start\r\n"
    "         2,   05/13/2022 05:00:29.715 PM, -2.9931, 0.0507\r\n"
    "         3,   05/13/2022 05:00:29.716 PM, -2.9928, 0.0534, DAQ Pause\r\n"
    "         4,   05/13/2022 05:01:35.899 PM, -2.9925, 0.0501, DAQ Resume\r\n";

mrid::CsvReadOptions channels(std::vector<std::string> text = {}) {
  return {{"CHANNEL0", "CHANNEL1"}, std::move(text), std::nullopt};
}

}  // namespace

TEST_CASE("a DAQ export: preamble skipped, header found, unused columns ignored", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "raw.txt";
  write_file(file, kDaqExport);
  const auto table = mrid::read_csv(file, channels({"Events"}));
  CHECK(table.header_line == 7);
  CHECK(table.header == std::vector<std::string>{"CHANNEL0", "CHANNEL1"});
  CHECK(table.column("CHANNEL0", file) == vec({-2.9934, -2.9931, -2.9928, -2.9925}));
  CHECK(table.column("CHANNEL1", file) == vec({0.0504, 0.0507, 0.0534, 0.0501}));
  CHECK(table.text_column("Events", file) ==
        std::vector<std::string>{"DAQ Start", "", "DAQ Pause", "DAQ Resume"});
  CHECK(table.row_lines == std::vector<long>{8, 9, 10, 11});
  CHECK_THAT(error_of([&] { table.text_column("Notes", file); }),
             Contains(file.string()) && Contains("no text column 'Notes'") && Contains("'Events'"));
}

TEST_CASE("the numeric columns come back in the order asked for", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "raw.txt";
  write_file(file, kDaqExport);
  const auto table = mrid::read_csv(file, {{"CHANNEL1", "Sample Number"}, {}, std::nullopt});
  CHECK(table.header == std::vector<std::string>{"CHANNEL1", "Sample Number"});
  CHECK(table.columns[1] == vec({1, 2, 3, 4}));
  CHECK(table.text_columns.empty());
}

TEST_CASE("header_row names the header line when detection would pick another", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "two_headers.csv";
  // The export repeats the names on line 1 above a comment; the real header is line 3.
  write_file(file, "x,f\n# units below\nx,f\n1,2\n3,4\n");
  // Detected, line 1 is the header and line 3 is a bad data row.
  CHECK_THAT(error_of([&] { mrid::read_csv(file, {{"x", "f"}, {}, std::nullopt}); }),
             Contains(file.string() + ":3:1: non-numeric cell 'x' in column 'x'"));
  const auto table = mrid::read_csv(file, {{"x", "f"}, {}, 3L});
  CHECK(table.header_line == 3);
  CHECK(table.column("f", file) == vec({2, 4}));
}

TEST_CASE("header_row errors name the file and the line", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "h.csv";
  write_file(file, "# note\nx,f\n1,2\n");
  CHECK_THAT(error_of([&] { mrid::read_csv(file, {{"x"}, {}, 9L}); }),
             Contains(file.string()) && Contains("[csv] header_row = 9") &&
                 Contains("the file has 3 lines"));
  CHECK_THAT(error_of([&] { mrid::read_csv(file, {{"x"}, {}, 1L}); }),
             Contains(file.string() + ":1:") && Contains("blank or comment line"));
  CHECK_THAT(error_of([&] { mrid::read_csv(file, {{"x", "force"}, {}, 2L}); }),
             Contains(file.string() + ":2:") && Contains("no column 'force'") &&
                 Contains("it has 'x', 'f'"));
}

TEST_CASE("no line naming every wanted column is an error naming them", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "raw.txt";
  write_file(file, kDaqExport);
  const auto message =
      error_of([&] { mrid::read_csv(file, {{"CHANNEL0", "CHANNEL2"}, {"Events"}, std::nullopt}); });
  CHECK_THAT(message, Contains(file.string()) &&
                          Contains("no header row names all of the columns 'CHANNEL0', "
                                   "'CHANNEL2', 'Events'") &&
                          Contains("line 7") && Contains("no column 'CHANNEL2'") &&
                          Contains("[csv] header_row"));
  write_file(file, "1,2\n3,4\n");
  CHECK_THAT(error_of([&] { mrid::read_csv(file, {{"x"}, {}, std::nullopt}); }),
             Contains("no header row names all of the columns 'x'") &&
                 Contains("[csv] header_row"));
}

TEST_CASE("a trailing delimiter and empty cells in unused columns are accepted", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "white_noise.csv";
  // Every line, header included, ends with a separator; 'temp' and 'note' are
  // unused and hold empty cells, text and a date.
  write_file(file,
             "time,disp,force,temp,note,\n"
             "0,1.5,-2,,,\n"
             "0.001,1.6,-2.5,21.4,ok,\n"
             "0.002,1.7,-3,,2022-05-13,\n");
  const auto table = mrid::read_csv(file, {{"time", "disp", "force"}, {}, std::nullopt});
  CHECK(table.column("force", file) == vec({-2, -2.5, -3}));
  CHECK(table.row_lines == std::vector<long>{2, 3, 4});
}

TEST_CASE("ragged rows are fine while the wanted cells are there", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "ragged.csv";
  write_file(file, "a,b,c,events\n1,2,3\n4,5,6,mark,extra,cells\n7,8\n");
  const auto table = mrid::read_csv(file, {{"a", "b"}, {"events"}, std::nullopt});
  CHECK(table.column("b", file) == vec({2, 5, 8}));
  CHECK(table.text_column("events", file) == std::vector<std::string>{"", "mark", ""});
  // Asking for 'c' too makes the last row too short: file:line:column of its end.
  CHECK_THAT(error_of([&] { mrid::read_csv(file, {{"a", "c"}, {}, std::nullopt}); }),
             Contains(file.string() + ":4:4: 2 cells, header has 4: no cell for column 'c' "
                                      "(column 3 of the header on line 1)"));
}

TEST_CASE("quoted names, quoted separators, semicolons, a BOM and CRLF", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "quoted.csv";
  const std::string separator = GENERATE(std::string(","), std::string(";"));
  const std::string s = separator;
  write_file(file, "\xEF\xBB\xBF\"Time (s)\"" + s + "\"Force, N\"" + s + "\"say \"\"hi\"\"\"\r\n" +
                       "0" + s + "\"12.5\"" + s + "\"a, b\"\r\n" + "1" + s + "-3" + s + "plain\r\n");
  const auto table = mrid::read_csv(file, {{"Time (s)", "Force, N"}, {"say \"hi\""}, std::nullopt});
  CHECK(table.column("Force, N", file) == vec({12.5, -3}));
  CHECK(table.text_column("say \"hi\"", file) == std::vector<std::string>{"a, b", "plain"});
}

TEST_CASE("duplicate names only matter when a wanted column is ambiguous", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "dup.csv";
  write_file(file, "x,note,f,note,,\n1,a,2,b,,\n");
  CHECK(mrid::read_csv(file, {{"x", "f"}, {}, std::nullopt}).column("f", file) == vec({2}));
  CHECK_THAT(error_of([&] { mrid::read_csv(file, {{"x"}, {"note"}, std::nullopt}); }),
             Contains(file.string() + ":1:10: column name 'note' appears twice in the header "
                                      "(columns 2 and 4)"));
}

TEST_CASE("bad wanted cells in a DAQ export still name file:line:column", "[io][csv]") {
  TempDir dir;
  const auto file = dir / "bad.csv";
  std::string content;
  std::string expected;
  SECTION("empty wanted cell") {
    content = "pre: 1\nn,x,f,ev\n1,0.5,,\n";
    expected = file.string() + ":3:7: empty cell in column 'f'";
  }
  SECTION("non-numeric wanted cell") {
    content = "n,x,f,ev\n1,0.5,2\n2,oops,3,DAQ Stop\n";
    expected = file.string() + ":3:3: non-numeric cell 'oops' in column 'x'";
  }
  SECTION("non-finite wanted cell") {
    content = "n,x,f,ev\n1,inf,2\n";
    expected = file.string() + ":2:3: non-finite value 'inf' in column 'x'";
  }
  write_file(file, content);
  CHECK_THAT(error_of([&] { mrid::read_csv(file, {{"x", "f"}, {"ev"}, std::nullopt}); }),
             Contains(expected));
}

TEST_CASE("the real 1 kHz export loads fast", "[io][csv][real]") {
  const auto file = fs::path(MRID_SOURCE_DIR) / "fixtures" / "real" / "raw_sine_ME10mm2Hz.txt";
  // Best of three: the suite runs in parallel on shared machines. An idle
  // Release build takes ~30 ms; the bound only catches a gross regression
  // (a quadratic step would take seconds), not the noise of a busy machine.
  double best_ms = 1e9;
  for (int i = 0; i < 3; ++i) {
    const auto start = std::chrono::steady_clock::now();
    const auto table = mrid::read_csv(file, channels({"Events"}));
    best_ms = std::min(best_ms, std::chrono::duration<double, std::milli>(
                                    std::chrono::steady_clock::now() - start).count());
    CHECK(table.columns[0].size() == 51700);
    CHECK(table.text_columns[0].size() == 51700);
    CHECK(table.text_columns[0].front() == "DAQ Start");
  }
  WARN("read_csv of the 3 MB export: " << best_ms << " ms (best of 3)");
#ifdef NDEBUG
  CHECK(best_ms < 500);
#endif
}
