// The table writers against outputs of the iostream/printf writers they
// replaced (tests/data/golden_tables, made by mrid 0.1.0 before the change;
// see the README there): every file, value by value.
//
// Tolerances: CSV cells have 10 significant digits and header floats 9, and
// the tables' steady loop is now integrated target to target (the n = 2 step
// is exact, so the fewer steps change only rounding, ≤ 4e-13 relative): a
// printed value may then differ by one unit in its last digit, 1e-9 of the
// value. tables.json and the .mat files hold full doubles: 1e-12 relative.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <unistd.h>

#include "fit/fit_json.h"
#include "io/mat.h"
#include "tables/tables.h"

namespace fs = std::filesystem;

namespace {

const fs::path kGolden = fs::path(MRID_SOURCE_DIR) / "tests" / "data" / "golden_tables";

std::string slurp(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  REQUIRE(in);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool close(double a, double b, double rel) { return std::abs(a - b) <= rel * std::max(1.0, std::abs(a)); }

// Splits text into numbers and the text between them; the text must match
// exactly, the numbers within `rel`. Returns how many numbers were compared.
std::size_t compare_numbers_in_text(const std::string& ours, const std::string& theirs, double rel,
                                    const std::string& file) {
  static const std::regex number(R"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)");
  auto split = [](const std::string& s, std::vector<std::string>& text, std::vector<double>& nums) {
    std::size_t last = 0;
    for (auto it = std::sregex_iterator(s.begin(), s.end(), number); it != std::sregex_iterator(); ++it) {
      text.push_back(s.substr(last, static_cast<std::size_t>(it->position()) - last));
      nums.push_back(std::stod(it->str()));
      last = static_cast<std::size_t>(it->position() + it->length());
    }
    text.push_back(s.substr(last));
  };
  std::vector<std::string> ta, tb;
  std::vector<double> na, nb;
  split(ours, ta, na);
  split(theirs, tb, nb);
  INFO(file);
  REQUIRE(na.size() == nb.size());
  CHECK(ta == tb);
  std::size_t bad = 0;
  for (std::size_t k = 0; k < na.size(); ++k)
    if (!close(na[k], nb[k], rel) && ++bad < 5) FAIL_CHECK("number " << k << ": " << na[k] << " vs " << nb[k]);
  CHECK(bad == 0);
  return na.size();
}

void compare_json(const nlohmann::json& a, const nlohmann::json& b, const std::string& path, std::size_t& n) {
  INFO(path);
  if (a.is_number() && b.is_number()) {
    ++n;
    if (!close(a.get<double>(), b.get<double>(), 1e-12)) FAIL_CHECK(a.get<double>() << " vs " << b.get<double>());
    return;
  }
  REQUIRE(a.type() == b.type());
  if (a.is_object()) {
    // Keys added since the golden files were written: the rest must match.
    const auto added = [&](const std::string& key) {
      const std::string at = path + "/" + key;
      return at == "/saturated_fraction" || at == "/provenance/options/axes_from";
    };
    std::size_t new_keys = 0;
    for (auto it = a.begin(); it != a.end(); ++it) new_keys += added(it.key()) && !b.contains(it.key());
    REQUIRE(a.size() == b.size() + new_keys);
    for (auto it = a.begin(); it != a.end(); ++it) {
      if (added(it.key()) && !b.contains(it.key())) continue;
      REQUIRE(b.contains(it.key()));
      if (path + "/" + it.key() == "/provenance/fit_json") continue;  // where the file was
      compare_json(it.value(), b[it.key()], path + "/" + it.key(), n);
    }
  } else if (a.is_array()) {
    REQUIRE(a.size() == b.size());
    for (std::size_t k = 0; k < a.size(); ++k) compare_json(a[k], b[k], path + "/" + std::to_string(k), n);
  } else {
    CHECK(a == b);
  }
}

void check_against_golden(const std::string& kind) {
  const fs::path golden = kGolden / kind;
  const mrid::FitRecord record = mrid::read_fit_json(golden / "fit.json");
  mrid::TableOptions o;  // the grids the golden files were made with
  o.velocity_mm_s = {-95.0, 95.0, 5.0};
  o.current_a = {0.0, 1.1, 0.1};
  o.force_n = {-540.0, 480.0, 60.0};
  o.stroke = mrid::table_stroke(record, o, (golden / "fit.json").string());
  const mrid::TableSet t = mrid::build_tables(record, o);
  mrid::TableProvenance p;
  p.fit_json = golden / "fit.json";
  p.model = mrid::table_model_json(record.summary.joint.model);
  p.options = o;
  p.stroke = *o.stroke;
  const fs::path out = fs::temp_directory_path() / ("mrid-golden-" + kind + "-" + std::to_string(::getpid()));
  mrid::write_tables(out, t, p);

  std::size_t numbers = 0;
  for (const char* csv : {"force_accel.csv", "force_decel.csv", "current_accel.csv", "current_decel.csv"})
    numbers += compare_numbers_in_text(slurp(out / csv), slurp(golden / csv), 1e-9, csv);
  numbers += compare_numbers_in_text(slurp(out / "mrid_tables.h"), slurp(golden / "mrid_tables.h"), 1e-9,
                                     "mrid_tables.h");
  compare_json(nlohmann::json::parse(slurp(out / "tables.json")),
               nlohmann::json::parse(slurp(golden / "tables.json")), "", numbers);
  for (const char* mat : {"DataLookup.mat", "CurrentLookup.mat"})
    for (const std::string& name : mrid::list_mat_variables(golden / mat)) {
      INFO(mat << " " << name);
      const Eigen::MatrixXd a = mrid::read_mat_matrix(out / mat, name);
      const Eigen::MatrixXd b = mrid::read_mat_matrix(golden / mat, name);
      REQUIRE(a.rows() == b.rows());
      REQUIRE(a.cols() == b.cols());
      CHECK(((a - b).array().abs() <= 1e-12 * b.array().abs().max(1.0)).all());
      numbers += static_cast<std::size_t>(a.size());
    }
  fs::remove_all(out);
  // 12 × 39 forward and 39 × 18 inverse cells, two branches, in 8 files.
  CHECK(numbers > 10000);
}

}  // namespace

TEST_CASE("table files match the earlier writer's, value by value: varying-shape joint model") {
  check_against_golden("joint");
}

TEST_CASE("table files match the earlier writer's, value by value: thesis model") {
  check_against_golden("thesis");
}
