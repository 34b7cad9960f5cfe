// MAT files through matio: round trips in v5 and v7.3, class conversion, every
// error path, silence of the libraries' own loggers, and atomic writes.
#include <catch2/catch.hpp>
#include <matio.h>
#include <unistd.h>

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

// Writes one variable with raw matio, to make the classes mrid never writes.
void write_raw(const fs::path& file, matvar_t* var) {
  mat_t* mat = Mat_CreateVer(file.c_str(), nullptr, MAT_FT_MAT5);
  REQUIRE(mat != nullptr);
  REQUIRE(var != nullptr);
  REQUIRE(Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE) == 0);
  Mat_VarFree(var);
  REQUIRE(Mat_Close(mat) == 0);
}

template <typename T>
void write_numeric(const fs::path& file, const std::string& name, matio_classes cls,
                   matio_types type, std::vector<T> values) {
  std::array<size_t, 2> dims{1, values.size()};
  write_raw(file, Mat_VarCreate(name.c_str(), cls, type, 2, dims.data(), values.data(), 0));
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
  SECTION("int16") {
    write_numeric<std::int16_t>(file, "x", MAT_C_INT16, MAT_T_INT16, {-32768, 0, 32767});
    CHECK(mrid::read_mat_vector(file, "x") == Eigen::Vector3d(-32768, 0, 32767));
  }
  SECTION("uint8") {
    write_numeric<std::uint8_t>(file, "x", MAT_C_UINT8, MAT_T_UINT8, {0, 128, 255});
    CHECK(mrid::read_mat_vector(file, "x") == Eigen::Vector3d(0, 128, 255));
  }
  SECTION("single") {
    // 0.5, -1.25 and 3 are exact in float, so the double values are exact too.
    write_numeric<float>(file, "x", MAT_C_SINGLE, MAT_T_SINGLE, {0.5f, -1.25f, 3.0f});
    CHECK(mrid::read_mat_vector(file, "x") == Eigen::Vector3d(0.5, -1.25, 3.0));
  }
  SECTION("int32 and uint64") {
    write_numeric<std::int32_t>(file, "x", MAT_C_INT32, MAT_T_INT32, {-100000, 7, 2000000000});
    CHECK(mrid::read_mat_vector(file, "x") == Eigen::Vector3d(-100000, 7, 2000000000));
    write_numeric<std::uint64_t>(file, "y", MAT_C_UINT64, MAT_T_UINT64, {1, 2, 1ull << 40});
    CHECK(mrid::read_mat_vector(file, "y") == Eigen::Vector3d(1, 2, std::ldexp(1.0, 40)));
  }
}

TEST_CASE("non-numeric variables are rejected naming file and variable", "[io][mat]") {
  TempDir dir;
  const auto file = dir / "odd.mat";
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
                                  MAT_F_COMPLEX));
    expected_kind = "complex";
  }
  SECTION("char") {
    write_raw(file, Mat_VarCreate("bad", MAT_C_CHAR, MAT_T_UINT8, 2, dims.data(), letters.data(), 0));
    expected_kind = "char";
  }
  SECTION("sparse") {
    write_raw(file, Mat_VarCreate("bad", MAT_C_SPARSE, MAT_T_DOUBLE, 2, dims.data(), &sparse,
                                  MAT_F_DONT_COPY_DATA));
    expected_kind = "sparse";
  }
  SECTION("struct") {
    std::array<size_t, 2> one{1, 1};
    const char* fields[] = {"a", nullptr};
    matvar_t* s = Mat_VarCreateStruct2("bad", 2, one.data(), fields);
    double value = 1.0;
    Mat_VarSetStructFieldByName(
        s, "a", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, one.data(), &value, 0));
    write_raw(file, s);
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
