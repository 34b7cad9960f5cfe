// The documentation as a user meets it: the README's tutorial runs as
// written on a copy of the shared real recordings, and every relative link
// of the README and docs/ leads to a file that exists.
#include <catch2/catch.hpp>

#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "cli_support.h"

using namespace mrid::testing;
namespace fs = std::filesystem;

namespace {

// The shell lines of the README's first ```sh block under "## Tutorial".
std::vector<std::string> tutorial_commands() {
  std::istringstream readme(read_file(source_path("README.md")));
  std::vector<std::string> commands;
  bool in_section = false, in_block = false;
  for (std::string line; std::getline(readme, line);) {
    if (line.rfind("## ", 0) == 0) in_section = line.rfind("## Tutorial", 0) == 0;
    if (!in_section) continue;
    if (line == "```sh") in_block = true;
    else if (line == "```" && in_block) break;
    else if (in_block && !line.empty()) commands.push_back(line);
  }
  return commands;
}

}  // namespace

TEST_CASE("the README's tutorial runs as written and gives what it says") {
  const auto commands = tutorial_commands();
  REQUIRE(commands.size() == 7);
  // The page's first line puts the build's mrid on PATH, from the repository root.
  REQUIRE(commands[0] == "export PATH=\"$PWD/build/src:$PATH\"");
  TempDir work;
  fs::create_directories(work / "fixtures");
  fs::copy(source_path("fixtures/real"), work / "fixtures" / "real");
  fs::create_directories(work / "build" / "src");
  fs::create_symlink(MRID_BINARY, work / "build" / "src" / "mrid");
  std::string script = "set -e\ncd '" + work.path().string() + "'\n";
  for (const std::string& c : commands) script += c + "\n";
  write_file(work / "tutorial.sh", script);
  const int status = std::system(("bash '" + (work / "tutorial.sh").string() + "' >'" +
                                  (work / "out.txt").string() + "' 2>&1").c_str());
  INFO(read_file(work / "out.txt"));
  REQUIRE(status == 0);
  const fs::path damper = work / "my-damper";
  // Step 1: one [[file]] block per export, the rates from their headers.
  const std::string manifest = read_file(damper / "campaign.toml");
  CHECK(std::count(manifest.begin(), manifest.end(), '\n') > 20);
  CHECK(manifest.find("[[file]]") != std::string::npos);
  // Step 2: the family the page names, a report beside the fit.
  const auto fit = nlohmann::json::parse(read_file(damper / "fit" / "fit.json"));
  CHECK(fit["model_family"] == "boucwen-power");
  CHECK(fs::is_regular_file(damper / "fit" / "report.html"));
  // Step 3: the tables and both lookups.
  for (const char* f : {"DataLookup.mat", "CurrentLookup.mat", "tables.json", "mrid_tables.h", "mrid_lookup.h",
                        "mrid_lookup.m"})
    CHECK(fs::is_regular_file(damper / "tables" / f));
  // Step 4: the held-out stroke's five runs scored, with the speed warning.
  const auto val = nlohmann::json::parse(read_file(damper / "held-out" / "validation.json"));
  CHECK(val["runs"].size() == 5);
  CHECK(val["warnings"].dump().find("the fastest fitted stroke") != std::string::npos);
  CHECK(fs::is_regular_file(damper / "held-out" / "validation.html"));
}

TEST_CASE("every relative link of the README and docs leads to a file") {
  std::vector<fs::path> pages = {source_path("README.md")};
  for (const auto& e : fs::directory_iterator(source_path("docs")))
    if (e.path().extension() == ".md") pages.push_back(e.path());
  REQUIRE(pages.size() >= 10);
  const std::regex link(R"(\]\(([^)#\s]+)(#[^)]*)?\))");
  int checked = 0;
  for (const fs::path& page : pages) {
    const std::string text = read_file(page);
    for (auto it = std::sregex_iterator(text.begin(), text.end(), link); it != std::sregex_iterator(); ++it) {
      const std::string target = (*it)[1].str();
      if (target.find("://") != std::string::npos || target.rfind("mailto:", 0) == 0) continue;
      INFO(page.filename().string() << " links to " << target);
      CHECK(fs::exists(page.parent_path() / target));
      ++checked;
    }
  }
  CHECK(checked >= 20);
}

// The documentation states what holds, not when it was measured.
TEST_CASE("no development-log wording in the README and docs") {
  std::vector<fs::path> pages = {source_path("README.md")};
  for (const auto& e : fs::directory_iterator(source_path("docs")))
    if (e.path().extension() == ".md") pages.push_back(e.path());
  const std::regex journal(R"((latest|this|previous|earlier) stop|stop +before|previous build)",
                           std::regex::icase);
  for (const fs::path& page : pages) {
    INFO(page.filename().string());
    CHECK_FALSE(std::regex_search(read_file(page), journal));
  }
}
