// CSV traces and table exports: parsing details, round trips, every error path.
#include <catch2/catch.hpp>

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
