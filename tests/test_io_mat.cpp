// MAT files through matio: round trips in v5 and v7.3, class conversion, every
// error path, silence of the libraries' own loggers, and atomic writes.
#include <catch2/catch.hpp>
#include <matio.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>

#include "core/atomic_file.h"
#include "core/text_sink.h"
#include "io/mat.h"
#include "test_io_support.h"

using Catch::Matchers::Contains;
using mrid::testing::error_of;
using mrid::testing::TempDir;
namespace fs = std::filesystem;

namespace {

const fs::path kDataDir = fs::path(MRID_SOURCE_DIR) / "tests" / "data" / "io";

Eigen::MatrixXd sample_matrix() {
  Eigen::MatrixXd m(3, 4);
  m << 1.0, -2.5, 3.25, 1e-300,  //
      0.1, 0.2, 0.30000000000000004, -0.0,  //
      1e300, 7.0, -8.125, 12345.6789;
  return m;
}

// Writes one variable with raw matio, to make the classes mrid never writes
// (and, compressed, the v7 files MATLAB's `save` writes by default).
void write_raw(const fs::path& file, matvar_t* var, matio_compression compression = MAT_COMPRESSION_NONE) {
  mat_t* mat = Mat_CreateVer(file.c_str(), nullptr, MAT_FT_MAT5);
  REQUIRE(mat != nullptr);
  REQUIRE(var != nullptr);
  REQUIRE(Mat_VarWrite(mat, var, compression) == 0);
  Mat_VarFree(var);
  REQUIRE(Mat_Close(mat) == 0);
}

template <typename T>
void write_numeric(const fs::path& file, const std::string& name, matio_classes cls,
                   matio_types type, std::vector<T> values, matio_compression compression) {
  std::array<size_t, 2> dims{1, values.size()};
  write_raw(file, Mat_VarCreate(name.c_str(), cls, type, 2, dims.data(), values.data(), 0), compression);
}

void truncate_to(const fs::path& file, std::uintmax_t fraction_numerator, std::uintmax_t denominator) {
  fs::resize_file(file, fs::file_size(file) * fraction_numerator / denominator);
}

// Runs `action` with stderr redirected to a file and returns what was printed.
std::string stderr_of(const std::function<void()>& action, const fs::path& capture) {
  std::fflush(stderr);
  const int saved = ::dup(2);
  std::FILE* sink = std::fopen(capture.c_str(), "w");
  ::dup2(::fileno(sink), 2);
  action();
  std::fflush(stderr);
  ::dup2(saved, 2);
  ::close(saved);
  std::fclose(sink);
  return mrid::testing::read_file(capture);
}

}  // namespace

TEST_CASE("write_mat and read_mat_matrix round-trip exactly in v5 and v7.3", "[io][mat]") {
  TempDir dir;
  const auto version = GENERATE(mrid::MatVersion::v5, mrid::MatVersion::v73);
  const auto file = dir / "tables.mat";
  Eigen::VectorXd row(5);
  row << 0.0, 0.1, 0.2, 0.3, 0.4;
  mrid::write_mat(file, {{"Fqa", sample_matrix()}, {"vq", row.transpose()}, {"empty", {}}}, version);

  // v7.3 (HDF5) lists variables alphabetically, v5 in file order: compare sorted.
  auto names = mrid::list_mat_variables(file);
  std::sort(names.begin(), names.end());
  CHECK(names == std::vector<std::string>{"Fqa", "empty", "vq"});
  // Doubles are stored bit for bit, so equality is exact (no tolerance).
  const Eigen::MatrixXd back = mrid::read_mat_matrix(file, "Fqa");
  REQUIRE(back.rows() == 3);
  REQUIRE(back.cols() == 4);
  CHECK(back == sample_matrix());
  const Eigen::VectorXd vector = mrid::read_mat_vector(file, "vq");
  CHECK(vector == row);
  CHECK(mrid::read_mat_matrix(file, "empty").size() == 0);
  CHECK(mrid::testing::files_in(dir.path()) == std::vector<std::string>{"tables.mat"});
}

// mrid writes v5 itself (so that writing tables does not load matio): the
// bytes must be what matio's own writer produces, which MATLAB, scipy and
// matio read. Names around the 4-character packed-tag limit and the 8-byte
// padding, empty, scalar, row, column and non-finite values.
TEST_CASE("mrid's MAT v5 writer writes what matio writes, byte for byte", "[io][mat]") {
  TempDir dir;
  Eigen::MatrixXd special(2, 3);
  special << 0.0, -0.0, std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN(),
      -1e-310, 1.7976931348623157e308;
  const std::vector<mrid::MatVariable> vars = {
      {"a", sample_matrix()},        {"Fqa", Eigen::MatrixXd::Constant(1, 1, 3.5)},
      {"abcd", Eigen::RowVectorXd::LinSpaced(7, -1, 1)}, {"abcde", Eigen::VectorXd::LinSpaced(9, 0, 8)},
      {"abcdefgh", special},         {"abcdefghi", {}},
      {std::string(63, 'x'), sample_matrix().transpose()}};
  mrid::write_mat(dir / "mrid.mat", vars, mrid::MatVersion::v5);

  const auto reference = dir / "matio.mat";
  mat_t* mat = Mat_CreateVer(reference.c_str(), "MATLAB 5.0 MAT-file, written by mrid", MAT_FT_MAT5);
  REQUIRE(mat);
  for (const auto& v : vars) {
    std::array<size_t, 2> dims{static_cast<size_t>(v.value.rows()), static_cast<size_t>(v.value.cols())};
    matvar_t* var = Mat_VarCreate(v.name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims.data(),
                                  const_cast<double*>(v.value.data()), MAT_F_DONT_COPY_DATA);
    REQUIRE(var);
    REQUIRE(Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE) == 0);
    Mat_VarFree(var);
  }
  REQUIRE(Mat_Close(mat) == 0);
  const std::string ours = mrid::testing::read_file(dir / "mrid.mat");
  CHECK(ours.size() == mrid::testing::read_file(reference).size());
  CHECK(ours == mrid::testing::read_file(reference));
  for (const auto& v : vars) {
    INFO(v.name);
    const Eigen::MatrixXd back = mrid::read_mat_matrix(dir / "mrid.mat", v.name);
    REQUIRE(back.rows() == v.value.rows());
    REQUIRE(back.cols() == v.value.cols());
    if (v.value.size() > 0)  // bit for bit: NaN and -0 included
      CHECK(std::memcmp(back.data(), v.value.data(), sizeof(double) * static_cast<size_t>(v.value.size())) == 0);
  }
}

TEST_CASE("read_mat_vector accepts a column vector and rejects a matrix", "[io][mat]") {
  TempDir dir;
  const auto file = dir / "v.mat";
  Eigen::VectorXd column(3);
  column << 4, 5, 6;
  mrid::write_mat(file, {{"col", column}, {"m", sample_matrix()}});
  CHECK(mrid::read_mat_vector(file, "col") == column);
  const auto message = error_of([&] { mrid::read_mat_vector(file, "m"); });
  CHECK_THAT(message, Contains(file.string()) && Contains("'m'") && Contains("3x4") &&
                          Contains("expected a vector"));
}

TEST_CASE("numeric classes other than double are converted exactly", "[io][mat]") {
  TempDir dir;
  const auto file = dir / "classes.mat";
  const auto compression = GENERATE(MAT_COMPRESSION_NONE, MAT_COMPRESSION_ZLIB);
  SECTION("int16") {
    write_numeric<std::int16_t>(file, "x", MAT_C_INT16, MAT_T_INT16, {-32768, 0, 32767}, compression);
    CHECK(mrid::read_mat_vector(file, "x") == Eigen::Vector3d(-32768, 0, 32767));
  }
  SECTION("uint8") {
    write_numeric<std::uint8_t>(file, "x", MAT_C_UINT8, MAT_T_UINT8, {0, 128, 255}, compression);
    CHECK(mrid::read_mat_vector(file, "x") == Eigen::Vector3d(0, 128, 255));
  }
  SECTION("single") {
    // 0.5, -1.25 and 3 are exact in float, so the double values are exact too.
    write_numeric<float>(file, "x", MAT_C_SINGLE, MAT_T_SINGLE, {0.5f, -1.25f, 3.0f}, compression);
    CHECK(mrid::read_mat_vector(file, "x") == Eigen::Vector3d(0.5, -1.25, 3.0));
  }
  SECTION("double stored as int16, as MATLAB saves whole numbers") {
    write_numeric<std::int16_t>(file, "x", MAT_C_DOUBLE, MAT_T_INT16, {-3, 0, 300}, compression);
    CHECK(mrid::read_mat_vector(file, "x") == Eigen::Vector3d(-3, 0, 300));
  }
  SECTION("integer classes stored wider take the value matio gives them") {
    write_numeric<double>(file, "x", MAT_C_INT16, MAT_T_DOUBLE, {3.7, -2.5, 32767.0}, compression);
    mat_t* mat = Mat_Open(file.c_str(), MAT_ACC_RDONLY);
    REQUIRE(mat);
    matvar_t* var = Mat_VarRead(mat, "x");
    REQUIRE(var);
    REQUIRE(var->class_type == MAT_C_INT16);
    const auto* reference = static_cast<const std::int16_t*>(var->data);
    const Eigen::VectorXd ours = mrid::read_mat_vector(file, "x");
    REQUIRE(ours.size() == 3);
    for (int i = 0; i < 3; ++i) CHECK(ours[i] == reference[i]);
    Mat_VarFree(var);
    Mat_Close(mat);
  }
  SECTION("int32 and uint64") {
    write_numeric<std::int32_t>(file, "x", MAT_C_INT32, MAT_T_INT32, {-100000, 7, 2000000000}, compression);
    CHECK(mrid::read_mat_vector(file, "x") == Eigen::Vector3d(-100000, 7, 2000000000));
    write_numeric<std::uint64_t>(file, "y", MAT_C_UINT64, MAT_T_UINT64, {1, 2, 1ull << 40}, compression);
    CHECK(mrid::read_mat_vector(file, "y") == Eigen::Vector3d(1, 2, std::ldexp(1.0, 40)));
  }
}

TEST_CASE("non-numeric variables are rejected naming file and variable", "[io][mat]") {
  TempDir dir;
  const auto file = dir / "odd.mat";
  const auto compression = GENERATE(MAT_COMPRESSION_NONE, MAT_COMPRESSION_ZLIB);
  std::array<size_t, 2> dims{1, 3};
  std::string expected_kind;
  std::vector<double> re{1, 2, 3}, im{0, 1, 0};
  mat_complex_split_t complex_data{re.data(), im.data()};
  std::string letters = "abc";
  std::array<mat_uint32_t, 1> ir{0};
  std::array<mat_uint32_t, 4> jc{0, 1, 1, 1};
  std::array<double, 1> sparse_values{5.0};
  mat_sparse_t sparse{1, ir.data(), 1, jc.data(), 4, 1, sparse_values.data()};
  SECTION("complex") {
    write_raw(file, Mat_VarCreate("bad", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims.data(), &complex_data,
                                  MAT_F_COMPLEX), compression);
    expected_kind = "complex";
  }
  SECTION("char") {
    write_raw(file, Mat_VarCreate("bad", MAT_C_CHAR, MAT_T_UINT8, 2, dims.data(), letters.data(), 0), compression);
    expected_kind = "char";
  }
  SECTION("sparse") {
    write_raw(file, Mat_VarCreate("bad", MAT_C_SPARSE, MAT_T_DOUBLE, 2, dims.data(), &sparse,
                                  MAT_F_DONT_COPY_DATA), compression);
    expected_kind = "sparse";
  }
  SECTION("logical") {
    std::array<std::uint8_t, 3> flags{1, 0, 1};
    write_raw(file, Mat_VarCreate("bad", MAT_C_UINT8, MAT_T_UINT8, 2, dims.data(), flags.data(), MAT_F_LOGICAL),
              compression);
    expected_kind = "logical";
  }
  SECTION("3 dimensions") {
    std::array<size_t, 3> three{2, 1, 2};
    std::vector<double> values(4, 1.0);
    write_raw(file, Mat_VarCreate("bad", MAT_C_DOUBLE, MAT_T_DOUBLE, 3, three.data(), values.data(), 0),
              compression);
    CHECK_THAT(error_of([&] { mrid::read_mat_matrix(file, "bad"); }),
               Contains(file.string()) && Contains("'bad'") && Contains("2x1x2") && Contains("2 dimensions"));
    return;
  }
  SECTION("struct") {
    std::array<size_t, 2> one{1, 1};
    const char* fields[] = {"a", nullptr};
    matvar_t* s = Mat_VarCreateStruct2("bad", 2, one.data(), fields);
    double value = 1.0;
    Mat_VarSetStructFieldByName(
        s, "a", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, one.data(), &value, 0));
    write_raw(file, s, compression);
    expected_kind = "struct";
  }
  const auto message = error_of([&] { mrid::read_mat_matrix(file, "bad"); });
  CHECK_THAT(message, Contains(file.string()) && Contains("variable 'bad'") &&
                          Contains("is not a real numeric matrix") && Contains(expected_kind));
}

TEST_CASE("a missing variable is reported with the variables present", "[io][mat]") {
  TempDir dir;
  const auto file = dir / "0A4Hz.mat";
  mrid::write_mat(file, {{"C1V", Eigen::VectorXd::Zero(4)}, {"C3V", Eigen::VectorXd::Zero(4)}});
  const auto message = error_of([&] { mrid::read_mat_vector(file, "C2V"); });
  CHECK_THAT(message, Contains(file.string()) && Contains("no variable 'C2V'") &&
                          Contains("C1V, C3V"));
}

TEST_CASE("broken files are reported naming the file", "[io][mat]") {
  TempDir dir;
  const auto file = dir / "run.mat";
  std::string detail;
  SECTION("missing") { detail = "no such file"; }
  SECTION("empty") {
    mrid::testing::write_file(file, "");
    detail = "empty";
  }
  SECTION("a folder") {
    fs::create_directory(file);
    detail = "folder";
  }
  SECTION("a text file named .mat") {
    fs::copy_file(kDataDir / "text_named.mat", file);
    detail = "not a MAT file";
  }
  SECTION("v5 truncated inside the first variable") {
    mrid::write_mat(file, {{"C1V", Eigen::VectorXd::LinSpaced(1000, 0, 1)},
                           {"C2V", Eigen::VectorXd::LinSpaced(1000, 0, 1)}});
    truncate_to(file, 1, 4);
    detail = "truncated";
  }
  SECTION("v5 truncated inside the last variable") {
    mrid::write_mat(file, {{"C1V", Eigen::VectorXd::LinSpaced(1000, 0, 1)},
                           {"C2V", Eigen::VectorXd::LinSpaced(1000, 0, 1)}});
    truncate_to(file, 9, 10);
    detail = "truncated";
  }
  SECTION("v7.3 truncated") {
    mrid::write_mat(file, {{"C1V", Eigen::VectorXd::LinSpaced(1000, 0, 1)}}, mrid::MatVersion::v73);
    truncate_to(file, 1, 2);
    detail = "truncated";
  }
  const auto list_message = error_of([&] { mrid::list_mat_variables(file); });
  CHECK_THAT(list_message, Contains(file.string()) && Contains(detail));
  const auto read_message = error_of([&] { mrid::read_mat_vector(file, "C1V"); });
  CHECK_THAT(read_message, Contains(file.string()) && Contains(detail));
}

TEST_CASE("matio and HDF5 print nothing of their own on bad files", "[io][mat]") {
  // No v7.3 file may be written in this test: matio's v7.3 writer switches
  // HDF5's error printing off as a side effect, which would hide a regression.
  // truncated_v73.mat is the first 3000 bytes of a matio v7.3 file holding C1V.
  TempDir dir;
  const auto v5 = dir / "v5.mat";
  mrid::write_mat(v5, {{"C1V", Eigen::VectorXd::Zero(3)}});
  const auto printed = stderr_of(
      [&] {
        CHECK_THAT(error_of([&] { mrid::read_mat_vector(kDataDir / "truncated_v73.mat", "C1V"); }),
                   Contains("truncated"));
        CHECK_THAT(error_of([&] { mrid::read_mat_vector(v5, "nope"); }), Contains("'nope'"));
        CHECK_THAT(error_of([&] { mrid::read_mat_vector(kDataDir / "text_named.mat", "C1V"); }),
                   Contains("not a MAT file"));
      },
      dir / "stderr.txt");
  CHECK(printed.empty());
}

TEST_CASE("write_mat rejects names MATLAB cannot load", "[io][mat]") {
  TempDir dir;
  const auto file = dir / "t.mat";
  CHECK_THAT(error_of([&] { mrid::write_mat(file, {{"2abc", Eigen::MatrixXd::Zero(1, 1)}}); }),
             Contains(file.string()) && Contains("'2abc'") && Contains("not a valid MATLAB name"));
  CHECK_THAT(error_of([&] {
               mrid::write_mat(file, {{"a", Eigen::MatrixXd::Zero(1, 1)}, {"a", Eigen::MatrixXd::Zero(1, 1)}});
             }),
             Contains(file.string()) && Contains("'a' given twice"));
  CHECK(mrid::testing::files_in(dir.path()).empty());
}

TEST_CASE("a failed atomic write keeps the previous file and leaves no temporary", "[io][atomic]") {
  TempDir dir;
  const auto file = dir / "DataLookup.mat";
  mrid::write_mat(file, {{"Fqa", sample_matrix()}});
  const std::string before = mrid::testing::read_file(file);

  SECTION("the writer throws after writing part of the temporary") {
    const auto message = error_of([&] {
      mrid::write_atomically(file, [&](const fs::path& tmp) {
        mrid::testing::write_file(tmp, "half a file");
        throw mrid::Error(file.string() + ": simulated failure");
      });
    });
    CHECK_THAT(message, Contains("simulated failure"));
  }
  SECTION("a text writer fails mid-way") {
    CHECK_THROWS_AS(mrid::write_text_atomically(file,
                                                [](std::ostream& out) {
                                                  out << "partial";
                                                  throw std::runtime_error("boom");
                                                }),
                    std::runtime_error);
  }
  SECTION("a streamed text fails after several chunks have reached the temporary") {
    CHECK_THROWS_AS(mrid::write_streamed_atomically(file,
                                                    [](mrid::TextSink& out) {
                                                      for (int k = 0; k < 4; ++k)
                                                        out.put(std::string(mrid::TextSink::kChunk, 'x'));
                                                      throw std::runtime_error("boom");
                                                    }),
                    std::runtime_error);
  }
  SECTION("a streamed text into a folder that does not exist") {
    const auto elsewhere = dir / "missing" / "x.csv";
    CHECK_THAT(error_of([&] { mrid::write_streamed_atomically(elsewhere, [](mrid::TextSink& out) { out += "x"; }); }),
               Contains(elsewhere.string()) && Contains("cannot open"));
  }
  SECTION("write_mat into a folder that does not exist") {
    const auto elsewhere = dir / "missing" / "x.mat";
    CHECK_THAT(error_of([&] { mrid::write_mat(elsewhere, {{"a", sample_matrix()}}); }),
               Contains(elsewhere.string()));
  }
  CHECK(mrid::testing::read_file(file) == before);
  CHECK(mrid::testing::files_in(dir.path()) == std::vector<std::string>{"DataLookup.mat"});
}

// The sink hands its chunk on whenever room() cannot be met: pieces of every
// size, straddling chunk boundaries, must arrive whole and in order.
TEST_CASE("a streamed text arrives whole across chunk boundaries, in a file and in a string", "[io][atomic]") {
  std::string expected;
  const auto compose = [&](mrid::TextSink& out, bool record) {
    for (std::size_t k = 0; k < 40000; ++k) {
      const std::size_t n = 1 + (k * 7919) % 29;  // 1..29 characters
      char* p = out.room(n);
      for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<char>('a' + (k + i) % 26);
      out.end_at(p + n);
      if (record) expected.append(p, n);
      if (k % 997 == 0) {  // now and then a piece larger than a chunk
        const std::string big(mrid::TextSink::kChunk + 123, static_cast<char>('A' + k % 26));
        out.put(big);
        if (record) expected += big;
      }
      out += '\n';
      if (record) expected += '\n';
    }
  };
  TempDir dir;
  const auto file = dir / "long.txt";
  mrid::write_streamed_atomically(file, [&](mrid::TextSink& out) { compose(out, true); });
  REQUIRE(expected.size() > 10 * mrid::TextSink::kChunk);
  CHECK(mrid::testing::read_file(file) == expected);
  std::string in_memory;
  {
    mrid::StringSink sink(in_memory);
    compose(sink, false);
  }
  CHECK(in_memory == expected);
  CHECK(mrid::testing::files_in(dir.path()) == std::vector<std::string>{"long.txt"});
  std::string unused;
  mrid::StringSink sink(unused);
  CHECK_THROWS_AS(sink.room(mrid::TextSink::kChunk + 1), std::logic_error);  // never room it cannot give
}

TEST_CASE("an atomic write that cannot be renamed into place names the target", "[io][atomic]") {
  TempDir dir;
  const auto target = dir / "out.csv";
  fs::create_directories(target / "occupied");  // a non-empty folder cannot be replaced by a file
  const auto message = error_of([&] {
    mrid::write_text_atomically(target, [](std::ostream& out) { out << "x\n"; });
  });
  CHECK_THAT(message, Contains(target.string()) && Contains("cannot replace"));
  CHECK(mrid::testing::files_in(dir.path()) == std::vector<std::string>{"out.csv"});
}

// replace_file swaps a regular file out instead of renaming over it; what a
// user sees must be what rename gives: the new content under the name, the
// previous file untouched for whoever still holds it, no leftover.
TEST_CASE("replacing an output keeps the previous file intact for its other names", "[io][atomic]") {
  TempDir dir;
  const auto target = dir / "tables.json", kept = dir / "kept.json";
  mrid::testing::write_file(target, "old\n");
  fs::create_hard_link(target, kept);  // stands for a reader that still has the old file
  mrid::write_text_atomically(target, [](std::ostream& out) { out << "new\n"; });
  CHECK(mrid::testing::read_file(target) == "new\n");
  CHECK(mrid::testing::read_file(kept) == "old\n");
  CHECK(mrid::testing::files_in(dir.path()) == std::vector<std::string>{"kept.json", "tables.json"});

  SECTION("a symbolic link in the way is replaced, not its target") {
    const auto link = dir / "link.json";
    fs::create_symlink(kept, link);
    mrid::write_text_atomically(link, [](std::ostream& out) { out << "via link\n"; });
    CHECK_FALSE(fs::is_symlink(link));
    CHECK(mrid::testing::read_file(link) == "via link\n");
    CHECK(mrid::testing::read_file(kept) == "old\n");
  }
  SECTION("a target that does not exist yet is simply moved into place") {
    const auto from = dir / ".staged", to = dir / "fresh.csv";
    mrid::testing::write_file(from, "x\n");
    CHECK_FALSE(mrid::replace_file(from, to));
    CHECK(mrid::testing::read_file(to) == "x\n");
    CHECK_FALSE(fs::exists(from));
  }
  SECTION("put_in_place leaves the previous file at the staged name, and says so") {
    const auto from = dir / ".staged";
    mrid::testing::write_file(from, "newer\n");
    bool previous_at_from = false;
    CHECK_FALSE(mrid::put_in_place(from, target, previous_at_from));
    CHECK(previous_at_from);
    CHECK(mrid::testing::read_file(target) == "newer\n");
    CHECK(mrid::testing::read_file(from) == "new\n");
    const auto fresh = dir / "fresh.csv";
    CHECK_FALSE(mrid::put_in_place(from, fresh, previous_at_from));
    CHECK_FALSE(previous_at_from);
    CHECK(mrid::testing::read_file(fresh) == "new\n");
    CHECK_FALSE(fs::exists(from));
  }
}

// Found by fuzz/fuzz_mat; they crash (or overrun buffers inside) Debian's
// libhdf5 1.10.8 and libmatio 1.5.23 when read in-process:
//   hdf5_segv.mat           SEGV in H5F__accum_read (a Release build crashes too)
//   hdf5_heap_overread.mat  heap-buffer-overflow in H5O__attr_open_by_name
//   matio_huge_cell.mat     a v5 cell whose dimensions ask calloc for 200 TB
// Read in a child process, each ends in an mrid::Error naming the file. What
// the message says depends on whether the library crashed (it does under
// ASan, and for hdf5_segv always) or read garbage it then rejected.
TEST_CASE("MAT files that crash matio or HDF5 end in an error naming the file", "[io][mat]") {
  for (const char* name : {"hdf5_segv.mat", "hdf5_heap_overread.mat", "matio_huge_cell.mat"}) {
    const fs::path file = kDataDir / name;
    INFO(name);
    const auto list_message = error_of([&] { mrid::list_mat_variables(file); });
    const auto read_message = error_of([&] { mrid::read_mat_vector(file, "C1V"); });
    // Listing may succeed (the damage is in a variable's data, read only
    // later) or fail, depending on the build; it must not take the test down.
    CHECK((list_message == "<no error>" || list_message.find(file.string()) != std::string::npos));
    CHECK_THAT(read_message, Contains(file.string()));
  }
  CHECK_THAT(error_of([&] { mrid::read_mat_vector(kDataDir / "hdf5_segv.mat", "C1V"); }),
             Contains("corrupt"));
}

TEST_CASE("read_mat_vectors reads several files at once and names the one that crashes",
          "[io][mat]") {
  TempDir dir;
  const Eigen::VectorXd a = Eigen::VectorXd::LinSpaced(500, -1, 1);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(7, 3, 4);
  mrid::write_mat(dir / "one.mat", {{"C1V", a}, {"C2V", b}});
  mrid::write_mat(dir / "two.mat", {{"C1V", b}, {"C2V", a}}, mrid::MatVersion::v73);
  const auto both = mrid::read_mat_vectors({{dir / "one.mat", {"C1V", "C2V"}},
                                            {dir / "two.mat", {"C2V", "C1V"}}});
  REQUIRE(both.size() == 2);
  CHECK(both[0][0] == a);
  CHECK(both[0][1] == b);
  CHECK(both[1][0] == a);
  CHECK(both[1][1] == b);
  CHECK(mrid::read_mat_vectors({}).empty());

  SECTION("the first failing file's error wins, whatever is wrong with a later one") {
    CHECK_THAT(error_of([&] {
                 mrid::read_mat_vectors({{dir / "one.mat", {"X"}}, {dir / "missing.mat", {"C1V"}}});
               }),
               Contains("one.mat") && Contains("'X'") && !Contains("no such file"));
    CHECK_THAT(error_of([&] {
                 mrid::read_mat_vectors({{dir / "two.mat", {"X"}}, {dir / "one.mat", {"Y"}}});
               }),
               Contains("two.mat") && Contains("'X'"));
  }
  SECTION("an ordinary error names its file") {
    CHECK_THAT(error_of([&] {
                 mrid::read_mat_vectors({{dir / "one.mat", {"C1V"}}, {dir / "two.mat", {"C3V"}}});
               }),
               Contains("two.mat") && Contains("'C3V'"));
  }
  SECTION("a crash in the middle is pinned on the file that caused it") {
    fs::copy_file(kDataDir / "hdf5_segv.mat", dir / "bad.mat");
    const auto message = error_of([&] {
      mrid::read_mat_vectors(
          {{dir / "one.mat", {"C1V"}}, {dir / "bad.mat", {"C1V"}}, {dir / "two.mat", {"C1V"}}});
    });
    CHECK_THAT(message, Contains("bad.mat") && Contains("corrupt"));
  }
}

TEST_CASE("a MAT header with an unknown version word is refused before matio reads it", "[io][mat]") {
  TempDir dir;
  const auto file = dir / "future.mat";
  mrid::write_mat(file, {{"C1V", Eigen::VectorXd::Zero(3)}});
  std::string bytes = mrid::testing::read_file(file);
  REQUIRE(bytes.substr(126, 2) == "IM");  // written in this machine's byte order
  bytes[124] = 0x00;                      // little-endian 0x0300
  bytes[125] = 0x03;
  mrid::testing::write_file(file, bytes);
  CHECK_THAT(error_of([&] { mrid::read_mat_vector(file, "C1V"); }),
             Contains(file.string()) && Contains("header version 0x0300"));
}

namespace {

// The same file in the other byte order: the header's "IM" and version word,
// and every tag and value of mrid's own v5 layout (matrix, array flags,
// dimensions, name, real part), swapped.
std::string byte_swapped_v5(std::string bytes) {
  const auto swap_run = [&](size_t at, size_t count, size_t width) {
    for (size_t k = 0; k < count; ++k) std::reverse(bytes.begin() + at + k * width, bytes.begin() + at + (k + 1) * width);
  };
  const auto width_of = [](std::uint32_t type) -> size_t {
    switch (type) {
      case 1: case 2: return 1;
      case 5: case 6: return 4;
      case 9: return 8;
      default: FAIL("type " << type << " is not in mrid's v5 layout"); return 1;
    }
  };
  swap_run(124, 1, 2);
  std::swap(bytes[126], bytes[127]);
  for (size_t at = 128; at < bytes.size();) {
    std::uint32_t tag[2];
    std::memcpy(tag, bytes.data() + at, sizeof tag);
    REQUIRE(tag[0] == 14);  // miMATRIX
    const size_t end = at + 8 + tag[1];
    swap_run(at, 2, 4);
    for (size_t sub = at + 8; sub < end;) {
      std::uint32_t head[2];
      std::memcpy(head, bytes.data() + sub, sizeof head);
      if ((head[0] >> 16) != 0) {  // small data element: 4 bytes of tag, ≤ 4 of data
        const std::uint32_t type = head[0] & 0xFFFF, n = head[0] >> 16;
        swap_run(sub, 1, 4);
        swap_run(sub + 4, n / width_of(type), width_of(type));
        sub += 8;
      } else {
        swap_run(sub, 2, 4);
        swap_run(sub + 8, head[1] / width_of(head[0]), width_of(head[0]));
        sub += 8 + (head[1] + 7) / 8 * 8;
      }
    }
    at = (end + 7) / 8 * 8;
  }
  return bytes;
}

}  // namespace

TEST_CASE("v7 files (zlib-compressed variables) read exactly, as matio wrote them", "[io][mat]") {
  TempDir dir;
  const auto file = dir / "v7.mat";
  // Far beyond the reader's first 64 KiB of output, and barely compressible.
  Eigen::VectorXd long_trace(100000);
  for (Eigen::Index i = 0; i < long_trace.size(); ++i) long_trace[i] = std::sin(0.37 * i) * 1e3 + 1e-9 * i;
  const std::vector<mrid::MatVariable> vars = {
      {"C1V", long_trace}, {"m", sample_matrix()}, {"none", {}}, {"abcdefghij", Eigen::RowVectorXd::LinSpaced(5, 1, 5)}};
  mat_t* mat = Mat_CreateVer(file.c_str(), nullptr, MAT_FT_MAT5);
  REQUIRE(mat);
  for (const auto& v : vars) {
    std::array<size_t, 2> dims{static_cast<size_t>(v.value.rows()), static_cast<size_t>(v.value.cols())};
    matvar_t* var = Mat_VarCreate(v.name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims.data(),
                                  const_cast<double*>(v.value.data()), MAT_F_DONT_COPY_DATA);
    REQUIRE(Mat_VarWrite(mat, var, MAT_COMPRESSION_ZLIB) == 0);
    Mat_VarFree(var);
  }
  REQUIRE(Mat_Close(mat) == 0);
  REQUIRE(fs::file_size(file) < 8 * 100000);  // compressed indeed
  CHECK(mrid::list_mat_variables(file) == std::vector<std::string>{"C1V", "m", "none", "abcdefghij"});
  for (const auto& v : vars) {
    INFO(v.name);
    const Eigen::MatrixXd back = mrid::read_mat_matrix(file, v.name);
    REQUIRE(back.rows() == v.value.rows());
    REQUIRE(back.cols() == v.value.cols());
    CHECK(back == v.value);
  }
  mrid::write_mat(dir / "v5.mat", {{"C2V", long_trace.reverse()}});
  const auto both = mrid::read_mat_vectors({{file, {"C1V"}}, {dir / "v5.mat", {"C2V"}}});
  CHECK(both[0][0] == long_trace);
  CHECK(both[1][0] == long_trace.reverse());
}

TEST_CASE("a v5 file in the other byte order reads as in this machine's", "[io][mat]") {
  TempDir dir;
  Eigen::VectorXd trace = Eigen::VectorXd::LinSpaced(9, -2.5, 1e5);
  mrid::write_mat(dir / "native.mat", {{"m", sample_matrix()}, {"C1V", trace}, {"abcdefghi", {}}});
  const auto file = dir / "swapped.mat";
  mrid::testing::write_file(file, byte_swapped_v5(mrid::testing::read_file(dir / "native.mat")));
  REQUIRE(mrid::testing::read_file(file).substr(126, 2) == "MI");
  CHECK(mrid::list_mat_variables(file) == std::vector<std::string>{"m", "C1V", "abcdefghi"});
  CHECK(mrid::read_mat_matrix(file, "m") == sample_matrix());
  CHECK(mrid::read_mat_vector(file, "C1V") == trace);
  CHECK(mrid::read_mat_matrix(file, "abcdefghi").size() == 0);
}

TEST_CASE("corrupt v5 and v7 variables end in an error naming the file and what is wrong", "[io][mat]") {
  TempDir dir;
  const auto file = dir / "bad.mat";
  std::string expected;
  SECTION("dimensions larger than the data") {
    mrid::write_mat(file, {{"C1V", Eigen::Vector3d(1, 2, 3)}});
    std::string bytes = mrid::testing::read_file(file);
    // 128 header + 8 matrix tag + 16 array flags + 8 dimensions tag: rows.
    const std::int32_t rows = 1000000;
    std::memcpy(bytes.data() + 160, &rows, sizeof rows);
    mrid::testing::write_file(file, bytes);
    expected = "need 1000000";
  }
  SECTION("a negative dimension") {
    mrid::write_mat(file, {{"C1V", Eigen::Vector3d(1, 2, 3)}});
    std::string bytes = mrid::testing::read_file(file);
    const std::int32_t rows = -3;
    std::memcpy(bytes.data() + 160, &rows, sizeof rows);
    mrid::testing::write_file(file, bytes);
    expected = "negative dimension";
  }
  SECTION("compressed data that are not zlib's") {
    write_numeric<double>(file, "C1V", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, 2, 3}, MAT_COMPRESSION_ZLIB);
    std::string bytes = mrid::testing::read_file(file);
    REQUIRE(static_cast<unsigned char>(bytes[136]) == 0x78);  // zlib's header, after the element's tag
    bytes[136] = 0;
    mrid::testing::write_file(file, bytes);
    expected = "invalid";
  }
  SECTION("a compressed element cut short") {
    write_numeric<double>(file, "C1V", MAT_C_DOUBLE, MAT_T_DOUBLE, std::vector<double>(1000, 0.25),
                          MAT_COMPRESSION_ZLIB);
    std::string bytes = mrid::testing::read_file(file);
    std::uint32_t compressed = 0;
    std::memcpy(&compressed, bytes.data() + 132, sizeof compressed);
    compressed /= 2;  // the tag now ends the element halfway through the stream
    std::memcpy(bytes.data() + 132, &compressed, sizeof compressed);
    mrid::testing::write_file(file, bytes.substr(0, 136 + compressed));
    expected = "end early";
  }
  SECTION("a compressed element claiming more than deflate can hold") {
    // A matrix tag claiming 4 GB, deflated: a few bytes.
    std::uint32_t tag[2] = {14, 0xFFFFFFF0u};
    std::string packed(64, '\0');
    uLongf packed_bytes = packed.size();
    REQUIRE(compress(reinterpret_cast<Bytef*>(packed.data()), &packed_bytes, reinterpret_cast<const Bytef*>(tag),
                     sizeof tag) == Z_OK);
    mrid::write_mat(file, {});
    std::string bytes = mrid::testing::read_file(file).substr(0, 128);
    const std::uint32_t element[2] = {15, static_cast<std::uint32_t>(packed_bytes)};
    bytes.append(reinterpret_cast<const char*>(element), sizeof element);
    bytes.append(packed.data(), packed_bytes);
    mrid::testing::write_file(file, bytes);
    expected = "claims 4294967280 bytes";
  }
  const auto message = error_of([&] {
    mrid::list_mat_variables(file);
    mrid::read_mat_vector(file, "C1V");
  });
  CHECK_THAT(message, Contains(file.string()) && Contains("corrupt MAT file") && Contains(expected));
}
