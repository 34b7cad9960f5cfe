#include "io/run_selection.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <regex>
#include <set>

#include "core/error.h"
#include "core/number_text.h"

namespace mrid {

namespace fs = std::filesystem;

namespace {

struct Selector {
  std::string text;  // as typed, for messages
  enum class Kind { kNumbers, kCurrent, kFile } kind = Kind::kFile;
  int first = 0, last = 0;        // kNumbers, inclusive
  double current_a = 0.0;         // kCurrent
  std::string file;               // kFile
  std::optional<int> segment;     // kFile with ":K"
};

std::string trimmed(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

int run_number(const std::string& digits, const std::string& flag, const std::string& text) {
  // More digits than an int holds: no campaign has that many runs either.
  if (digits.size() > 6) throw Error(flag + " '" + text + "': no run has the number " + digits);
  const int n = std::stoi(digits);
  if (n < 1) throw Error(flag + " '" + text + "': runs are numbered from 1");
  return n;
}

Selector parse_selector(const std::string& raw, const std::string& flag) {
  static const std::regex numbers(R"(^(\d+)(?:\s*-\s*(\d+))?$)");
  static const std::regex current(R"(^(\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?\s*A$)");
  static const std::regex segment(R"(^(.+):(\d+)$)");
  Selector s;
  s.text = trimmed(raw);
  if (s.text.empty())
    throw Error(flag + ": an empty selector (expected run numbers like 3 or 1-5, a current like "
                "0.5A, or a file name, comma-separated)");
  std::smatch m;
  if (std::regex_match(s.text, m, numbers)) {
    s.kind = Selector::Kind::kNumbers;
    s.first = run_number(m[1].str(), flag, s.text);
    s.last = m[2].matched ? run_number(m[2].str(), flag, s.text) : s.first;
    if (s.last < s.first)
      throw Error(flag + " '" + s.text + "': a range goes from the lower run number to the higher (" +
                  std::to_string(s.last) + "-" + std::to_string(s.first) + ")");
  } else if (std::regex_match(s.text, current)) {
    s.kind = Selector::Kind::kCurrent;
    s.current_a = std::strtod(s.text.c_str(), nullptr);  // stops at the unit
  } else if (std::regex_match(s.text, m, segment)) {
    s.file = m[1].str();
    if (m[2].str().size() > 6) throw Error(flag + " '" + s.text + "': no file has that many segments");
    s.segment = std::stoi(m[2].str());
  } else {
    s.file = s.text;
  }
  return s;
}

std::vector<Selector> parse_list(const std::vector<std::string>& lists, const std::string& flag) {
  std::vector<Selector> out;
  for (const std::string& list : lists) {
    std::size_t begin = 0;
    while (true) {
      const std::size_t comma = list.find(',', begin);
      out.push_back(parse_selector(list.substr(begin, comma - begin), flag));
      if (comma == std::string::npos) break;
      begin = comma + 1;
    }
  }
  return out;
}

fs::path campaign_folder(const Campaign& c) {
  std::error_code ec;
  const fs::path source = fs::absolute(c.source, ec);
  return (fs::is_directory(source, ec) ? source : source.parent_path()).lexically_normal();
}

bool same_file(const RunTrace& run, const std::string& name, const fs::path& folder) {
  const fs::path wanted(name);
  if (run.file.filename() == wanted || run.file == wanted) return true;
  std::error_code ec;
  const fs::path rel = fs::absolute(run.file, ec).lexically_normal().lexically_relative(folder);
  return !ec && rel == wanted.lexically_normal();
}

bool matches(const Selector& s, const RunTrace& run, int number, const fs::path& folder) {
  switch (s.kind) {
    case Selector::Kind::kNumbers:
      return number >= s.first && number <= s.last;
    case Selector::Kind::kCurrent:
      // Currents are typed to a few digits, as in the manifest or file name.
      return std::abs(run.current_a - s.current_a) <= 1e-9 + 1e-6 * std::abs(s.current_a);
    case Selector::Kind::kFile:
      return (!s.segment || run.segment == s.segment) && same_file(run, s.file, folder);
  }
  return false;
}

// What the campaign holds, so a selector that matched nothing can be corrected.
std::string campaign_contents(const Campaign& c) {
  std::vector<std::string> files;
  std::set<double> currents;
  for (const RunTrace& run : c.runs) {
    const std::string name = run.file.filename().string();
    if (std::find(files.begin(), files.end(), name) == files.end()) files.push_back(name);
    currents.insert(run.current_a);
  }
  std::string text = "runs 1-" + std::to_string(c.runs.size()) + "; files ";
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (i == 8) {
      text += ", …";
      break;
    }
    text += (i ? ", " : "") + files[i];
  }
  text += "; currents ";
  bool first = true;
  for (double a : currents) text += (first ? "" : ", ") + general_text(a) + "A", first = false;
  return text;
}

// Which runs the flag's selectors pick; each selector must pick one.
std::vector<bool> picked(const Campaign& c, const std::vector<Selector>& selectors, const std::string& flag) {
  const fs::path folder = campaign_folder(c);
  std::vector<bool> hit(c.runs.size(), false);
  for (const Selector& s : selectors) {
    if (s.kind == Selector::Kind::kNumbers && s.last > static_cast<int>(c.runs.size()))
      throw Error(flag + " '" + s.text + "': " + c.source.string() + " has " + std::to_string(c.runs.size()) +
                  " runs (1-" + std::to_string(c.runs.size()) + ")");
    bool any = false;
    for (std::size_t i = 0; i < c.runs.size(); ++i) {
      const int number = c.runs[i].number > 0 ? c.runs[i].number : static_cast<int>(i + 1);
      if (matches(s, c.runs[i], number, folder)) hit[i] = any = true;
    }
    if (!any)
      throw Error(flag + " '" + s.text + "': matches no run of " + c.source.string() + " (" +
                  campaign_contents(c) + ")");
  }
  return hit;
}

}  // namespace

void select_runs(Campaign& campaign, const RunSelection& selection) {
  if (selection.empty()) return;
  const std::vector<Selector> keep = parse_list(selection.runs, "--runs");
  const std::vector<Selector> drop = parse_list(selection.exclude, "--exclude");
  const std::vector<bool> kept = keep.empty() ? std::vector<bool>(campaign.runs.size(), true)
                                              : picked(campaign, keep, "--runs");
  const std::vector<bool> dropped = drop.empty() ? std::vector<bool>(campaign.runs.size(), false)
                                                 : picked(campaign, drop, "--exclude");
  std::vector<RunTrace> runs;
  for (std::size_t i = 0; i < campaign.runs.size(); ++i)
    if (kept[i] && !dropped[i]) runs.push_back(std::move(campaign.runs[i]));
  if (runs.empty())
    throw Error(campaign.source.string() + ": --runs/--exclude leave none of its " +
                std::to_string(campaign.runs.size()) + " runs");
  campaign.runs = std::move(runs);
}

}  // namespace mrid
