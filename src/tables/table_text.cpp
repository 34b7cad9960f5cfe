#include "tables/table_text.h"

#include <algorithm>
#include <cstring>
#include <functional>
#include <string_view>


namespace mrid::table_text {

using nlohmann::json;

namespace {

// A text grown in place: each number is written straight into it (one
// small append per number cost more than its digits), room made in large steps.
class TextBuffer {
 public:
  explicit TextBuffer(std::size_t expected) { text_.resize(std::max<std::size_t>(expected, 4096)); }
  // Room for `n` more characters at the end; end_at() then says where they end.
  char* room(std::size_t n) {
    if (used_ + n > text_.size()) text_.resize(std::max(2 * text_.size(), used_ + n));
    return text_.data() + used_;
  }
  void end_at(const char* end) { used_ = static_cast<std::size_t>(end - text_.data()); }
  void put(std::string_view s) {
    std::memcpy(room(s.size()), s.data(), s.size());
    used_ += s.size();
  }
  std::string_view view() const { return {text_.data(), used_}; }
  std::string take() && {
    text_.resize(used_);
    return std::move(text_);
  }

 private:
  std::string text_;
  std::size_t used_ = 0;
};

char* put_chars(char* p, std::string_view s) {
  std::memcpy(p, s.data(), s.size());
  return p + s.size();
}

std::vector<DecimalDigits> axis_digits(const std::vector<double>& a) {
  std::vector<DecimalDigits> d(a.size());
  std::transform(a.begin(), a.end(), d.begin(), [](double v) { return decimal_digits(v); });
  return d;
}

// CSV cells: printf's "%.10g" (10 significant digits: far below the model's
// accuracy, short enough to read).
constexpr int kCsvDigits = 10;

// Each axis value's text, written once per file rather than once per row.
std::vector<std::string> csv_axis(const std::vector<DecimalDigits>& axis) {
  std::vector<std::string> text(axis.size());
  for (std::size_t k = 0; k < axis.size(); ++k) append_general(text[k], axis[k], kCsvDigits);
  return text;
}

std::string long_csv(const std::string& head, const GridDigits& g, const std::vector<std::string>& row_axis,
                     const std::vector<std::string>& col_axis, const std::vector<std::uint8_t>& codes) {
  TextBuffer os(head.size() + g.values.size() * 40);
  os.put(head);
  for (std::size_t r = 0; r < g.rows; ++r)
    for (std::size_t c = 0; c < g.cols; ++c) {
      char* p = os.room(row_axis[r].size() + col_axis[c].size() + kMaxNumberChars + 8);
      p = put_chars(p, row_axis[r]);
      *p++ = ',';
      p = put_chars(p, col_axis[c]);
      *p++ = ',';
      p = write_general(p, g(r, c), kCsvDigits);
      *p++ = ',';
      p = write_int(p, codes[r * g.cols + c]);
      *p++ = '\n';
      os.end_at(p);
    }
  return std::move(os).take();
}

const char* branch_text(bool acc) { return acc ? "accelerating (a > 0)" : "decelerating (a <= 0)"; }

// A float literal valid in C99 and C++: printf's "%#.9gf" (9 digits hold a
// float exactly; "#" keeps the decimal point).
char* c_float(char* out, const DecimalDigits& d) {
  out = write_general_keep_point(out, d, 9);
  *out = 'f';
  return out + 1;
}

std::string c_float(double v) {
  char buf[kMaxNumberChars + 1];
  return std::string(buf, c_float(buf, decimal_digits(v)));
}

// Eight values per line: "\n  v, v, …".
template <typename Write>
void c_array(std::string& out, const std::string& decl, std::size_t count, Write&& write) {
  TextBuffer os(decl.size() + count * (kMaxNumberChars / 2) + 64);
  os.put(decl);
  os.put(" = {");
  for (std::size_t k = 0; k < count; ++k) {
    char* p = os.room(kMaxNumberChars + 8);
    p = put_chars(p, k % 8 == 0 ? std::string_view("\n  ") : std::string_view(" "));
    p = write(p, k);
    *p++ = ',';
    os.end_at(p);
  }
  os.put("\n};\n\n");
  out += os.view();
}

void c_array(std::string& os, const std::string& decl, const std::vector<DecimalDigits>& values) {
  c_array(os, decl, values.size(), [&](char* p, std::size_t k) { return c_float(p, values[k]); });
}

void c_array(std::string& os, const std::string& decl, const std::vector<std::uint8_t>& values) {
  c_array(os, decl, values.size(), [&](char* p, std::size_t k) { return write_int(p, values[k]); });
}

void c_axis_macros(std::string& os, const std::string& name, const std::vector<double>& a) {
  os += "#define MRID_TABLES_N_" + name + ' ' + std::to_string(a.size()) + '\n';
  os += "#define MRID_TABLES_" + name + "_MIN " + c_float(a.front()) + '\n';
  os += "#define MRID_TABLES_" + name + "_MAX " + c_float(a.back()) + '\n';
  os += "#define MRID_TABLES_" + name + "_STEP " +
        c_float((a.back() - a.front()) / static_cast<double>(a.size() - 1)) + "\n\n";
}

void json_number(std::string& out, const json& v) {
  if (v.is_number_float()) append_json_number(out, v.get<double>());
  else out += v.dump();
}

bool all_numbers(const json& a) {
  return std::all_of(a.begin(), a.end(), [](const json& e) { return e.is_number(); });
}

std::string indent(int depth) { return std::string(static_cast<std::size_t>(depth), ' '); }

// A grid as an array of rows, each row one line, at nesting `depth`;
// `cell(p, r, c)` writes a cell at p and returns its end.
template <typename Cell>
void json_rows(std::string& out, std::size_t rows, std::size_t cols, int depth, Cell&& cell) {
  const std::string pad = indent(depth + 1);
  TextBuffer b(rows * (pad.size() + 4) + rows * cols * 24);
  b.put("[\n");
  for (std::size_t r = 0; r < rows; ++r) {
    b.put(pad);
    b.put("[");
    for (std::size_t c = 0; c < cols; ++c) {
      char* p = b.room(kMaxNumberChars + 2);
      if (c) p = put_chars(p, ", ");
      b.end_at(cell(p, r, c));
    }
    b.put(r + 1 < rows ? "],\n" : "]\n");
  }
  b.put(indent(depth));
  b.put("]");
  out += b.view();
}

void json_grid(std::string& out, const GridDigits& g, int depth) {
  json_rows(out, g.rows, g.cols, depth,
            [&](char* p, std::size_t r, std::size_t c) { return write_json_number(p, g(r, c)); });
}

void json_codes(std::string& out, const FlagGrid<std::uint8_t>& g, int depth) {
  json_rows(out, g.rows, g.cols, depth, [&](char* p, std::size_t r, std::size_t c) { return write_int(p, g(r, c)); });
}

void json_axis(std::string& out, const std::vector<DecimalDigits>& a) {
  out += '[';
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (k) out += ", ";
    append_json_number(out, a[k]);
  }
  out += ']';
}

// {"accelerating": {a_name: grid, b_name: codes}, "decelerating": {…}} in
// key order (nlohmann's objects are sorted, and the file always was).
void json_branches(std::string& out, int depth, const std::string& values_name,
                   const std::function<void(bool, int)>& values, const std::string& codes_name,
                   const std::function<void(bool, int)>& codes) {
  const std::string pad1 = indent(depth + 1), pad2 = indent(depth + 2);
  const bool codes_first = codes_name < values_name;
  out += "{\n";
  for (bool acc : {true, false}) {
    out += pad1 + (acc ? "\"accelerating\": {\n" : "\"decelerating\": {\n");
    for (int k = 0; k < 2; ++k) {
      const bool is_codes = (k == 0) == codes_first;
      out += pad2 + '"' + (is_codes ? codes_name : values_name) + "\": ";
      (is_codes ? codes : values)(acc, depth + 2);
      out += k == 0 ? ",\n" : "\n";
    }
    out += pad1 + (acc ? "},\n" : "}\n");
  }
  out += indent(depth) + "}";
}

}  // namespace

GridDigits grid_digits(const Grid& g) {
  GridDigits d;
  d.rows = g.rows;
  d.cols = g.cols;
  d.values.resize(g.values.size());
  // Saturated inverse cells repeat the same current (most of an inverse
  // grid): a value equal bit for bit to its predecessor reuses its digits.
  for (std::size_t k = 0; k < g.values.size(); ++k)
    d.values[k] = k > 0 && std::memcmp(&g.values[k], &g.values[k - 1], sizeof(double)) == 0
                      ? d.values[k - 1]
                      : decimal_digits(g.values[k]);
  return d;
}

TableDigits axis_digits(const TableSet& t) {
  TableDigits d;
  d.velocity = axis_digits(t.velocity_mm_s);
  d.current = axis_digits(t.current_a);
  d.force = axis_digits(t.force_n);
  return d;
}

std::string forward_csv(const TableSet& t, const TableDigits& d, bool acc) {
  const std::string head = std::string("# mrid forward table, ") + branch_text(acc) +
                           " branch. Long format: one row per cell, current-major then velocity.\n"
                           "# flags: bit 1 = |v| beyond the stroke's peak velocity (value at peak held), "
                           "bit 2 = current outside the runs' range.\n"
                           "current_A,velocity_mm_s,force_N,flags\n";
  return long_csv(head, acc ? d.force_accel : d.force_decel, csv_axis(d.current), csv_axis(d.velocity),
                  (acc ? t.force_accel_flags : t.force_decel_flags).values);
}

std::string inverse_csv(const TableSet& t, const TableDigits& d, bool acc) {
  const std::string head = std::string("# mrid inverse table, ") + branch_text(acc) +
                           " branch. Long format: one row per cell, velocity-major then force demand.\n"
                           "# saturation: 0 = achieved, 1 = demand below every achievable force, "
                           "2 = demand above every achievable force (closest achievable used).\n"
                           "velocity_mm_s,force_N,current_A,saturation\n";
  return long_csv(head, acc ? d.current_accel : d.current_decel, csv_axis(d.velocity), csv_axis(d.force),
                  (acc ? t.current_accel_saturation : t.current_decel_saturation).values);
}

std::string c_header(const TableSet& t, const TableDigits& d) {
  std::string os;
  os.reserve(16 * 2 * (d.force_accel.values.size() + d.current_accel.values.size()) + 4096);
  os += "/* mrid lookup tables, generated by `mrid tables` (source: " + t.source + ").\n"
        " * Units: velocity mm/s, current A, force N. Branch ACCEL: a > 0, DECEL: a <= 0.\n"
        " * Forward FORCE_*[current][velocity]; inverse CURRENT_*[velocity][force].\n"
        " * Saturation codes: 0 achieved, 1 demand below, 2 demand above the achievable force.\n"
        " * Valid C99 and C++. */\n"
        "#ifndef MRID_TABLES_H\n#define MRID_TABLES_H\n\n"
        "#if defined(__GNUC__)\n#define MRID_TABLES_UNUSED __attribute__((unused))\n#else\n"
        "#define MRID_TABLES_UNUSED\n#endif\n\n";
  c_axis_macros(os, "VELOCITY", t.velocity_mm_s);
  c_axis_macros(os, "CURRENT", t.current_a);
  c_axis_macros(os, "FORCE", t.force_n);
  os += "#define MRID_TABLES_PEAK_VELOCITY " + c_float(t.peak_velocity_mm_s) + "\n\n";
  const std::string f = "static const float MRID_TABLES_UNUSED ";
  const std::string u = "static const unsigned char MRID_TABLES_UNUSED ";
  c_array(os, f + "mrid_velocity_mm_s[MRID_TABLES_N_VELOCITY]", d.velocity);
  c_array(os, f + "mrid_current_a[MRID_TABLES_N_CURRENT]", d.current);
  c_array(os, f + "mrid_force_n[MRID_TABLES_N_FORCE]", d.force);
  const std::string fwd = "[MRID_TABLES_N_CURRENT * MRID_TABLES_N_VELOCITY]";
  const std::string inv = "[MRID_TABLES_N_VELOCITY * MRID_TABLES_N_FORCE]";
  os += "/* Row-major flat arrays: FORCE_x[i * N_VELOCITY + j], CURRENT_x[j * N_FORCE + k]. */\n";
  c_array(os, f + "mrid_force_accel_n" + fwd, d.force_accel.values);
  c_array(os, f + "mrid_force_decel_n" + fwd, d.force_decel.values);
  c_array(os, f + "mrid_current_accel_a" + inv, d.current_accel.values);
  c_array(os, f + "mrid_current_decel_a" + inv, d.current_decel.values);
  c_array(os, u + "mrid_current_accel_saturation" + inv, t.current_accel_saturation.values);
  c_array(os, u + "mrid_current_decel_saturation" + inv, t.current_decel_saturation.values);
  os += "#endif /* MRID_TABLES_H */\n";
  return os;
}

void json_text(std::string& out, const json& v, int depth) {
  const std::string pad = indent(depth + 1);
  if (v.is_object() && !v.empty()) {
    out += "{\n";
    std::size_t k = 0;
    for (auto it = v.begin(); it != v.end(); ++it) {
      out += pad + json(it.key()).dump() + ": ";
      json_text(out, it.value(), depth + 1);
      out += ++k < v.size() ? ",\n" : "\n";
    }
    out += indent(depth) + "}";
  } else if (v.is_array() && !v.empty() && all_numbers(v)) {
    out += '[';
    for (std::size_t k = 0; k < v.size(); ++k) {
      if (k) out += ", ";
      json_number(out, v[k]);
    }
    out += ']';
  } else if (v.is_array() && !v.empty()) {
    out += "[\n";
    for (std::size_t k = 0; k < v.size(); ++k) {
      out += pad;
      json_text(out, v[k], depth + 1);
      out += k + 1 < v.size() ? ",\n" : "\n";
    }
    out += indent(depth) + "]";
  } else if (v.is_number()) {
    json_number(out, v);
  } else {
    out += v.dump();
  }
}

std::string tables_json(const TableSet& t, const TableDigits& d, const json& meta) {
  json keys = meta;
  for (const char* k : {"axes", "forward", "inverse"}) keys[k] = nullptr;  // written below
  std::string out;
  out.reserve(48 * (d.force_accel.values.size() + d.current_accel.values.size()) + (1 << 16));
  out += "{\n";
  std::size_t n = 0;
  for (auto it = keys.begin(); it != keys.end(); ++it) {
    out += ' ';
    out += json(it.key()).dump();
    out += ": ";
    if (it.key() == "axes") {
      out += "{\n  \"current_a\": ";
      json_axis(out, d.current);
      out += ",\n  \"force_n\": ";
      json_axis(out, d.force);
      out += ",\n  \"velocity_mm_s\": ";
      json_axis(out, d.velocity);
      out += "\n }";
    } else if (it.key() == "forward") {
      json_branches(
          out, 1, "force_n", [&](bool acc, int depth) { json_grid(out, acc ? d.force_accel : d.force_decel, depth); },
          "flags", [&](bool acc, int depth) { json_codes(out, acc ? t.force_accel_flags : t.force_decel_flags, depth); });
    } else if (it.key() == "inverse") {
      json_branches(
          out, 1, "current_a",
          [&](bool acc, int depth) { json_grid(out, acc ? d.current_accel : d.current_decel, depth); },
          "saturation",
          [&](bool acc, int depth) {
            json_codes(out, acc ? t.current_accel_saturation : t.current_decel_saturation, depth);
          });
    } else {
      json_text(out, it.value(), 1);
    }
    out += ++n < keys.size() ? ",\n" : "\n";
  }
  out += "}\n";
  return out;
}

}  // namespace mrid::table_text
