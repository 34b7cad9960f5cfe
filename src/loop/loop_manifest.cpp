#include "loop/loop_manifest.h"

#include <algorithm>
#include <optional>
#include <set>
#include <string_view>
#include <vector>

#include "core/error.h"
#include "io/tomlpp.h"

namespace mrid {

namespace {

struct Reader {
  std::filesystem::path file;

  std::string where(const toml::node* node) const {
    std::string w = file.string();
    if (node && node->source().begin.line > 0) w += ":" + std::to_string(node->source().begin.line);
    return w;
  }
  [[noreturn]] void fail(const toml::node* node, const std::string& key, const std::string& what) const {
    throw Error(where(node) + ": key '" + key + "': " + what);
  }
  double number(const toml::node& node, const std::string& key) const {
    if (const auto v = node.value<double>(); v && (node.is_floating_point() || node.is_integer())) return *v;
    fail(&node, key, "expected a number");
  }
  std::vector<std::string> strings(const toml::node& node, const std::string& key) const {
    const toml::array* a = node.as_array();
    if (!a) fail(&node, key, "expected an array of strings");
    std::vector<std::string> out;
    for (const toml::node& e : *a) {
      if (!e.is_string()) fail(&e, key, "expected an array of strings");
      out.push_back(*e.value<std::string>());
    }
    if (out.empty()) fail(&node, key, "the list is empty");
    return out;
  }
};

// Edits between two keys (insertions, deletions, substitutions).
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = up;
    }
  }
  return row[b.size()];
}

void check_keys(const Reader& rd, const toml::table& table, const std::string& parent,
                const std::set<std::string, std::less<>>& known) {
  for (auto&& [key, node] : table) {
    if (known.count(key.str())) continue;
    std::string hint;
    std::size_t best = std::max<std::size_t>(2, key.str().size() / 4) + 1;
    for (const std::string& k : known)
      if (const std::size_t d = edit_distance(key.str(), k); d < best) best = d, hint = k;
    const std::string name = parent.empty() ? std::string(key.str()) : parent + "." + std::string(key.str());
    std::string w = rd.file.string();
    if (key.source().begin.line > 0) w += ":" + std::to_string(key.source().begin.line);
    throw Error(w + ": unknown key '" + name + "'" +
                (hint.empty() ? std::string() : " — did you mean '" + (parent.empty() ? hint : parent + "." + hint) + "'?") +
                " (see docs/loop.md)");
  }
}

// A spec string's error, with the file and line in front.
template <typename F>
auto parsed(const Reader& rd, const toml::node* node, F&& parse) {
  try {
    return parse();
  } catch (const Error& e) {
    throw Error(rd.where(node) + ": " + e.what());
  }
}

}  // namespace

void read_loop_manifest(const std::filesystem::path& file, ClosedLoopOptions& o) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) throw Error(file.string() + ": no such loop manifest");
  toml::table root;
  try {
    root = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    std::string w = file.string();
    if (e.source().begin.line > 0) w += ":" + std::to_string(e.source().begin.line);
    throw Error(w + ": not valid TOML: " + std::string(e.description()));
  }
  const Reader rd{file};
  check_keys(rd, root, "", {"seat", "rate_hz", "substeps", "current_range", "controllers", "excitations"});
  if (const toml::node* seat = root.get("seat")) {
    const toml::table* t = seat->as_table();
    if (!t) rd.fail(seat, "seat", "expected a table ([seat])");
    check_keys(rd, *t, "seat", {"mass_kg", "stiffness_n_mm"});
    if (const toml::node* n = t->get("mass_kg")) o.loop.seat.mass_kg = rd.number(*n, "seat.mass_kg");
    if (const toml::node* n = t->get("stiffness_n_mm")) o.loop.seat.stiffness_n_mm = rd.number(*n, "seat.stiffness_n_mm");
    if (!(o.loop.seat.mass_kg > 0.0) || !(o.loop.seat.stiffness_n_mm > 0.0))
      rd.fail(seat, "seat", "mass_kg and stiffness_n_mm must be positive");
  }
  if (const toml::node* n = root.get("rate_hz")) {
    o.loop.controller_rate_hz = rd.number(*n, "rate_hz");
    if (!(o.loop.controller_rate_hz > 0.0)) rd.fail(n, "rate_hz", "must be positive");
  }
  if (const toml::node* n = root.get("substeps")) {
    const auto v = n->value<std::int64_t>();
    if (!n->is_integer() || !v || *v < 1 || *v > 1000) rd.fail(n, "substeps", "expected a whole number from 1 to 1000");
    o.loop.substeps = static_cast<int>(*v);
  }
  if (const toml::node* n = root.get("current_range")) {
    const toml::array* a = n->as_array();
    if (!a || a->size() != 2) rd.fail(n, "current_range", "expected [MIN, MAX] in A");
    o.loop.current = {rd.number(*a->get(0), "current_range"), rd.number(*a->get(1), "current_range")};
    if (!(o.loop.current.max_a > o.loop.current.min_a)) rd.fail(n, "current_range", "MAX must exceed MIN");
    o.current_range_given = true;
  }
  if (const toml::node* n = root.get("controllers")) {
    o.controllers.clear();
    for (const std::string& s : rd.strings(*n, "controllers"))
      o.controllers.push_back(parsed(rd, n, [&] { return parse_controller(s); }));
  }
  if (const toml::node* n = root.get("excitations")) {
    o.excitations.clear();
    for (const std::string& s : rd.strings(*n, "excitations")) {
      ExcitationSpec e = parsed(rd, n, [&] { return parse_excitation(s); });
      // A record's file is relative to the manifest, as a campaign's runs are.
      if (e.kind == ExcitationKind::record && e.file.is_relative()) e.file = file.parent_path() / e.file;
      o.excitations.push_back(e);
    }
  }
}

}  // namespace mrid
