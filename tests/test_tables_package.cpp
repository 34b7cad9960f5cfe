// The installed CMake package: `cmake --install` this build into a temporary
// prefix, then configure, build and run the example controller project in
// tests/find_package against it (find_package(mrid), mrid::lookup, mrid::tables,
// mrid::damper from C++ and strict C99).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "damper/damper.h"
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

  // The damper, from C++ and from C, on a fit of fixtures/bench: the forces
  // this process's Damper gives along the same signal, to the last digit
  // printed (the same code, compiled twice).
  REQUIRE(run(std::string("'") + MRID_BINARY + "' fit '" + MRID_SOURCE_DIR + "/fixtures/bench' -o " +
                  (work / "fit").string() + " --no-report -q",
              log) == 0);
  const fs::path fit = work / "fit" / "fit.json";
  mrid::Damper d = mrid::Damper::load(fit);
  const int n = 1000;
  Eigen::VectorXd time(n), x(n), v(n), i(n);
  for (int k = 0; k < n; ++k) {
    time[k] = k * 1e-3;
    x[k] = 5.0 * std::sin(2 * M_PI * 2.0 * time[k]);
    v[k] = 5.0 * 2 * M_PI * 2.0 * std::cos(2 * M_PI * 2.0 * time[k]);
    i[k] = time[k] < 0.5 ? 0.2 : 0.8;
  }
  const Eigen::VectorXd expected = d.simulate(time, x, v, i).force_n;
  for (const char* program : {"controller_damper_cpp", "controller_damper_c"}) {
    INFO(program);
    REQUIRE(run((work / "build" / program).string() + " " + fit.string(), log) == 0);
    std::istringstream out(read_text(log));
    std::string line;
    if (std::string(program) == "controller_damper_c") {
      std::getline(out, line);
      CHECK_THAT(line, Catch::StartsWith("family boucwen states 1"));
      for (int p = 0; p < d.parameter_count(); ++p) {
        std::getline(out, line);
        CHECK_THAT(line, Catch::StartsWith(d.parameter_names()[static_cast<std::size_t>(p)] + " ["));
      }
    }
    for (int k = 0; k < n; k += 100) {
      double f = NAN;
      out >> f;
      CHECK(f == Approx(expected[k]).epsilon(1e-12));
    }
  }
}
