// The installed CMake package: `cmake --install` this build into a temporary
// prefix, then configure, build and run the example controller project in
// tests/find_package against it (find_package(mrid), mrid::lookup, mrid::tables).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "report/truth_compare.h"
#include "tables/tables.h"

namespace fs = std::filesystem;

namespace {

int run(const std::string& cmd, const fs::path& log) {
  return std::system((cmd + " >" + log.string() + " 2>&1").c_str());
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("find_package(mrid): a controller project builds against the installed package") {
  const fs::path build_dir = fs::path(MRID_BINARY).parent_path().parent_path();
  const fs::path work = fs::temp_directory_path() / "mrid_test_tables_package";
  fs::remove_all(work);
  fs::create_directories(work);
  const fs::path log = work / "log.txt";
  INFO(read_text(log));
  REQUIRE(run("cmake --install " + build_dir.string() + " --prefix " + (work / "prefix").string(),
              log) == 0);
  INFO(read_text(log));
  REQUIRE(run("cmake -S " + std::string(MRID_SOURCE_DIR) + "/tests/find_package -B " +
                  (work / "build").string() + " -DCMAKE_PREFIX_PATH=" + (work / "prefix").string(),
              log) == 0);
  INFO(read_text(log));
  REQUIRE(run("cmake --build " + (work / "build").string() + " -j2", log) == 0);
  CHECK(run((work / "build" / "controller_build").string(), log) == 0);

  // The header-only lookup on tables written by this build: same answer as in-process.
  const mrid::CurrentModel m = mrid::truth_current_model();  // the thesis truth
  const mrid::TableSet t = mrid::build_tables(m, {4.0, 4.0}, {});
  mrid::write_tables(work / "tables", t, {});
  const double demand = std::round(t.force(60, 0.55, true));  // achievable at 60 mm/s
  REQUIRE(run((work / "build" / "controller_lookup").string() + " " + (work / "tables").string() +
                  " " + std::to_string(demand) + " 60",
              log) == 0);
  double current = 0, force = 0;
  std::istringstream(read_text(log)) >> current >> force;
  CHECK(current == Approx(t.current(demand, 60, true)).epsilon(1e-8));
  CHECK(current == Approx(0.55).margin(0.02));
  CHECK(force == Approx(demand).margin(1.0));  // the round-trip tolerance of test_tables
}
