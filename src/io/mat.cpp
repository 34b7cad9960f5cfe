#include "io/mat.h"

#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <functional>
#include <memory>
#include <set>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/file_util.h"
#include "core/format.h"
#include "core/isolated.h"
#include "io/mat_v5.h"
#include "io/matio_api.h"

namespace mrid {
namespace {

using mat_v5::variable_label;

// matio (and HDF5 underneath it, for v7.3 files) print their own diagnostics to
// stderr. Users should see one mrid message naming the file instead, so both
// are silenced the first time this module touches a file: matio's logger by a
// no-op (matio then routes HDF5's errors through it too), and HDF5's automatic
// error printing for the H5Fopen check below.
void ignore_matio_message(int /*level*/, char* /*message*/) {}

void silence_library_loggers() {
  static const bool silenced = [] {
    matio().LogInitFunc("mrid", ignore_matio_message);
    matio().h5_set_error_printing(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)silenced;
}

// The same, for a file about to be read or written: when matio cannot be
// loaded, the error names that file too.
void load_matio_for(const std::filesystem::path& file) {
  try {
    silence_library_loggers();
  } catch (const Error& e) {
    throw Error(file.string() + ": " + e.what());
  }
}

struct MatCloser {
  void operator()(mat_t* mat) const { matio().Close(mat); }
};
using MatFile = std::unique_ptr<mat_t, MatCloser>;

struct VarFreer {
  void operator()(matvar_t* var) const { matio().VarFree(var); }
};
using MatVar = std::unique_ptr<matvar_t, VarFreer>;

// matio "opens" a truncated v7.3 file (its MAT header is intact) and then
// finds no variables, so the HDF5 layer is asked directly.
void check_v73_opens(const std::filesystem::path& file) {
  // H5F_ACC_RDONLY is a macro that calls H5open() (a link-time symbol) then
  // yields 0; here it is spelt out through the loaded library.
  if (matio().h5_open() < 0) throw Error(file.string() + ": the HDF5 library failed to initialise");
  const hid_t id = matio().h5_file_open(file.c_str(), 0x0000u, H5P_DEFAULT);
  if (id < 0)
    throw Error(file.string() + ": truncated or corrupt MAT v7.3 (HDF5) file");
  matio().h5_file_close(id);
}

// MAT v5 and v7.3 files both open with a 128-byte header whose last two
// bytes are the endian indicator "IM" (or "MI"), just before the version word
// (0x0100 for v5, 0x0200 for v7.3). Anything else would be handed to matio's
// v4 reader, which accepts almost any bytes and can spend seconds or
// gigabytes on them (seen in fuzzing); the bench never writes v4.
struct MatHeader {
  MatVersion version;
  bool swapped;  // written in the other byte order than this machine's
};

MatHeader read_header(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  unsigned char header[128] = {};
  in.read(reinterpret_cast<char*>(header), sizeof header);
  // Bytes 126-127 hold 'M','I' written as a 16-bit integer: read back as "IM"
  // the file has this machine's byte order.
  const bool native = header[126] == 'I' && header[127] == 'M';
  const bool swapped = header[126] == 'M' && header[127] == 'I';
  if (in.gcount() != 128 || !(native || swapped))
    throw Error(file.string() +
                ": not a MAT file: no MATLAB v5/v7.3 header (MAT v4 and text files are not "
                "supported)");
  // The version word is in the file's byte order, like the "IM" after it.
  std::uint16_t version = 0;
  std::memcpy(&version, header + 124, sizeof version);
  if (swapped) version = static_cast<std::uint16_t>((version >> 8) | (version << 8));
  if (version == 0x0100) return {MatVersion::v5, swapped};
  if (version == 0x0200) return {MatVersion::v73, swapped};
  throw Error(fmt::format("{}: not a MAT file this reader supports (header version 0x{:04x}; "
                          "expected 0x0100 for v5/v7 or 0x0200 for v7.3)",
                          file.string(), version));
}

// What mrid checks by reading bytes itself before any reader sees the file.
MatHeader checked_header(const std::filesystem::path& file) {
  std::error_code ec;
  const auto status = std::filesystem::status(file, ec);
  if (!std::filesystem::exists(status)) throw Error(file.string() + ": no such file");
  if (std::filesystem::is_directory(status))
    throw Error(file.string() + ": is a folder, expected a MAT file");
  // matio accepts an empty file as an empty v4 MAT file; for mrid it is an error.
  if (std::filesystem::file_size(file, ec) == 0)
    throw Error(file.string() + ": file is empty (0 bytes), expected a MAT file");
  return read_header(file);
}

// A v7.3 file (v5 files are read by io/mat_v5.h).
MatFile open_with_matio(const std::filesystem::path& file) {
  MatFile mat(matio().Open(file.c_str(), MAT_ACC_RDONLY));
  if (!mat) throw Error(file.string() + ": not a MAT file (or unreadable)");
  check_v73_opens(file);
  return mat;
}

// A corrupt file can make matio or HDF5 crash, or (in principle) loop; a
// healthy bench file of a million samples reads in well under a second.
constexpr std::chrono::seconds kReadTimeLimit{30};

// What a reader child may allocate: room for the decompressed data of files
// compressed far better than bench traces are (noisy doubles barely
// compress), with copies, while a corrupt size field cannot take the
// machine's memory: 2 GiB plus 64 bytes per byte of file.
std::size_t read_memory_limit(std::uintmax_t file_bytes) {
  return (std::size_t{2} << 30) + 64 * static_cast<std::size_t>(file_bytes);
}

// MRID_MAT_IN_PROCESS=1 skips the child process: for running matio under a
// debugger, and for fuzz/fuzz_mat_in_process, which needs matio's coverage.
bool read_in_process() {
  const char* value = std::getenv("MRID_MAT_IN_PROCESS");
  return value && std::strcmp(value, "1") == 0;
}

std::string outcome_message(const std::filesystem::path& file, const IsolatedOutcome& r) {
  using Kind = IsolatedOutcome::Kind;
  switch (r.kind) {
    case Kind::crashed:
      return file.string() + ": corrupt MAT file: the MAT reader (matio/HDF5) " +
             (r.signal != 0 ? "crashed on it (" + signal_name(r.signal) + ")"
                            : "failed on it (exit status " + std::to_string(r.exit_status) + ")");
    case Kind::timed_out:
      return file.string() + ": corrupt MAT file? reading it did not finish within " +
             std::to_string(kReadTimeLimit.count()) + " s";
    case Kind::out_of_memory:
      return file.string() + ": corrupt MAT file? reading it needed more memory than the " +
             std::to_string(read_memory_limit(file_size_or_zero(file)) >> 20) + " MiB allowed";
    case Kind::not_started: return file.string() + ": cannot read: " + r.payload;
    default: return r.payload;  // the reader's own mrid::Error, which names the file
  }
}

// The reader process crashed or hung (rather than reporting an error).
struct ReaderDied : Error {
  using Error::Error;
};

// Runs `read` in a child process (see core/isolated.h) and returns what it
// returned; its errors, and the child's death, become one mrid::Error naming
// `file`, the one being read (or, with several, the only one that could have
// caused it: the callers retry file by file, see read_mat_vectors), whose
// size (or all files', `total_bytes`) sets the memory allowed.
std::string read_isolated(const std::filesystem::path& file, const std::function<std::string()>& read,
                          std::uintmax_t total_bytes) {
  if (read_in_process()) return read();
  const IsolatedOutcome outcome =
      run_isolated(read, kReadTimeLimit, read_memory_limit(total_bytes));
  using Kind = IsolatedOutcome::Kind;
  if (outcome.kind == Kind::crashed || outcome.kind == Kind::timed_out ||
      outcome.kind == Kind::out_of_memory)
    throw ReaderDied(outcome_message(file, outcome));
  if (outcome.kind != Kind::ok) throw Error(outcome_message(file, outcome));
  return outcome.payload;
}

// `read` runs on the open v7.3 file in a child process.
std::string read_with_matio(const std::filesystem::path& file,
                            const std::function<std::string(mat_t*)>& read) {
  // In the parent: the children then inherit an initialised HDF5 library
  // instead of each spending milliseconds initialising it again.
  load_matio_for(file);
  return read_isolated(
      file,
      [&] {
        const MatFile mat = open_with_matio(file);
        return read(mat.get());
      },
      file_size_or_zero(file));
}

std::vector<std::string> variable_names(mat_t* mat) {
  std::vector<std::string> names;
  matio().Rewind(mat);
  while (MatVar var{matio().VarReadNextInfo(mat)}) {
    if (var->name) names.emplace_back(var->name);
  }
  return names;
}

template <typename T>
void copy_converted(const void* data, Eigen::MatrixXd& out) {
  const T* values = static_cast<const T*>(data);
  for (Eigen::Index i = 0; i < out.size(); ++i) out.data()[i] = static_cast<double>(values[i]);
}

// matio stores the data of a read variable in the C type of its MATLAB class.
bool convert_numeric(const matvar_t& var, Eigen::MatrixXd& out) {
  switch (var.class_type) {
    case MAT_C_DOUBLE: copy_converted<double>(var.data, out); return true;
    case MAT_C_SINGLE: copy_converted<float>(var.data, out); return true;
    case MAT_C_INT8: copy_converted<std::int8_t>(var.data, out); return true;
    case MAT_C_UINT8: copy_converted<std::uint8_t>(var.data, out); return true;
    case MAT_C_INT16: copy_converted<std::int16_t>(var.data, out); return true;
    case MAT_C_UINT16: copy_converted<std::uint16_t>(var.data, out); return true;
    case MAT_C_INT32: copy_converted<std::int32_t>(var.data, out); return true;
    case MAT_C_UINT32: copy_converted<std::uint32_t>(var.data, out); return true;
    case MAT_C_INT64: copy_converted<std::int64_t>(var.data, out); return true;
    case MAT_C_UINT64: copy_converted<std::uint64_t>(var.data, out); return true;
    default: return false;
  }
}

// matio allocates rows × cols elements as the header says before reading any
// data: a corrupt dimension of 0xFFFFFFF3 made it malloc 32 GB (found by
// fuzz/fuzz_mat). Data cannot be larger than the file times deflate's best
// ratio (1032:1), so anything larger is refused before matio is asked to read it.
void check_size_plausible(const std::filesystem::path& file, const std::string& name,
                          const matvar_t& info) {
  constexpr long double kDeflateMaxRatio = 1032.0L;
  long double bytes = static_cast<long double>(matio().SizeOfClass(info.class_type));
  for (int d = 0; d < info.rank; ++d) bytes *= static_cast<long double>(info.dims[d]);
  std::error_code ec;
  const auto file_bytes = static_cast<long double>(std::filesystem::file_size(file, ec));
  if (!ec && bytes > kDeflateMaxRatio * file_bytes + 1024.0L)
    throw Error(variable_label(file, name) + ": corrupt MAT file (its dimensions " +
                std::to_string(info.dims[0]) + "x" +
                std::to_string(info.rank >= 2 ? info.dims[1] : 1) +
                " need far more data than the file holds)");
}

Eigen::MatrixXd read_matrix_with_matio(mat_t* mat, const std::filesystem::path& file,
                                       const std::string& name) {
  const MatVar info{matio().VarReadInfo(mat, name.c_str())};
  if (!info) throw mat_v5::missing_variable(file, name, variable_names(mat));
  mat_v5::check_real_matrix(file, name,
                            mat_v5::kind_of(info->class_type, info->isComplex != 0, info->isLogical != 0),
                            std::vector<std::int64_t>(info->dims, info->dims + info->rank));
  check_size_plausible(file, name, *info);
  const MatVar var{matio().VarRead(mat, name.c_str())};
  const size_t rows = info->rank >= 1 ? info->dims[0] : 0;
  const size_t cols = info->rank >= 2 ? info->dims[1] : 1;
  Eigen::MatrixXd out(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  if (out.size() == 0) return out;
  if (!var || !var->data)
    throw Error(variable_label(file, name) + ": its data cannot be read (file truncated or corrupt)");
  if (!convert_numeric(*var, out))
    throw Error(variable_label(file, name) + " is not a real numeric matrix (unsupported class)");
  return out;
}

Eigen::VectorXd as_vector(const std::filesystem::path& file, const std::string& name,
                          const Eigen::MatrixXd& m) {
  if (m.rows() != 1 && m.cols() != 1)
    throw Error(variable_label(file, name) + " is " + std::to_string(m.rows()) + "x" +
                std::to_string(m.cols()) + ", expected a vector (1xN or Nx1)");
  return Eigen::Map<const Eigen::VectorXd>(m.data(), m.size());
}

// Results cross from the child as bytes: names each followed by a NUL; a
// matrix as its row and column counts then its doubles, column-major.
void append_matrix(std::string& out, const Eigen::MatrixXd& m) {
  const std::array<std::int64_t, 2> shape{m.rows(), m.cols()};
  out.append(reinterpret_cast<const char*>(shape.data()), sizeof shape);
  if (m.size() > 0)
    out.append(reinterpret_cast<const char*>(m.data()), sizeof(double) * static_cast<size_t>(m.size()));
}

std::string encoded(const std::vector<Eigen::MatrixXd>& matrices) {
  size_t bytes = 0;
  for (const auto& m : matrices) bytes += 2 * sizeof(std::int64_t) + sizeof(double) * static_cast<size_t>(m.size());
  std::string out;
  out.reserve(bytes);  // one buffer: growing it would fault in every page twice
  for (const auto& m : matrices) append_matrix(out, m);
  return out;
}

Eigen::MatrixXd take_matrix(const std::string& bytes, size_t& offset) {
  std::array<std::int64_t, 2> shape{};
  const auto short_reply = [] { return Error("internal error: short reply from the MAT reader process"); };
  if (bytes.size() - offset < sizeof shape) throw short_reply();
  std::memcpy(shape.data(), bytes.data() + offset, sizeof shape);
  offset += sizeof shape;
  Eigen::MatrixXd m(shape[0], shape[1]);
  const size_t data_bytes = sizeof(double) * static_cast<size_t>(m.size());
  if (bytes.size() - offset < data_bytes) throw short_reply();
  if (data_bytes > 0) std::memcpy(m.data(), bytes.data() + offset, data_bytes);  // data() is null when empty
  offset += data_bytes;
  return m;
}

bool is_matlab_identifier(const std::string& name) {
  if (name.empty() || name.size() > 63 || !std::isalpha(static_cast<unsigned char>(name[0])))
    return false;
  for (char c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  return true;
}

void check_variables_writable(const std::filesystem::path& file,
                              const std::vector<MatVariable>& vars) {
  std::set<std::string> seen;
  for (const auto& var : vars) {
    if (!is_matlab_identifier(var.name))
      throw Error(file.string() + ": cannot write variable '" + var.name +
                  "': not a valid MATLAB name (letter, then letters, digits or '_', at most 63)");
    if (!seen.insert(var.name).second)
      throw Error(file.string() + ": variable '" + var.name + "' given twice");
  }
}

void write_variable(mat_t* mat, const std::filesystem::path& file, const MatVariable& var) {
  std::array<size_t, 2> dims{static_cast<size_t>(var.value.rows()),
                             static_cast<size_t>(var.value.cols())};
  // MAT_F_DONT_COPY_DATA: matio only borrows the Eigen buffer (column-major,
  // like MATLAB) and does not free it in Mat_VarFree.
  MatVar out{matio().VarCreate(var.name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims.data(),
                           const_cast<double*>(var.value.data()), MAT_F_DONT_COPY_DATA)};
  if (!out) throw Error(variable_label(file, var.name) + ": matio could not create it");
  if (matio().VarWrite(mat, out.get(), MAT_COMPRESSION_NONE) != 0)
    throw Error(variable_label(file, var.name) + ": write failed (disk full?)");
}

// MAT v5 (level 5) uncompressed, byte for byte as matio writes it (tested),
// written here rather than through matio so that writing tables does not load
// matio and HDF5 (io/matio_api.h). Each variable: a miMATRIX element holding
// the array flags (class double), the dimensions, the name (packed into its
// tag when it has at most 4 characters) and the column-major data.
namespace v5 {

constexpr std::uint32_t miINT8 = 1, miINT32 = 5, miUINT32 = 6, miDOUBLE = 9, miMATRIX = 14;
constexpr std::uint32_t mxDOUBLE_CLASS = 6;

void put32(std::string& out, std::uint32_t v) { out.append(reinterpret_cast<const char*>(&v), sizeof v); }

std::string file_header() {
  std::string h = "MATLAB 5.0 MAT-file, written by mrid";
  h += '\0';
  h.resize(124, ' ');  // text to byte 116, then the (unused) subsystem offset
  const std::uint16_t words[2] = {0x0100, ('M' << 8) | 'I'};  // version; "IM" in this byte order
  h.append(reinterpret_cast<const char*>(words), sizeof words);
  return h;
}

// The matrix element up to its data, whose tag ends it.
std::string variable_head(const std::filesystem::path& file, const MatVariable& var) {
  const auto too_large = [&] {
    return Error(variable_label(file, var.name) + ": too large for a MAT v5 file (4 GiB per variable)");
  };
  constexpr std::uint64_t kMax = 0xFFFFFFFFull;
  const std::uint64_t data_bytes = 8ull * static_cast<std::uint64_t>(var.value.size());
  if (static_cast<std::uint64_t>(var.value.rows()) > 0x7FFFFFFF ||
      static_cast<std::uint64_t>(var.value.cols()) > 0x7FFFFFFF || data_bytes > kMax - 256)
    throw too_large();
  std::string name;
  const auto length = static_cast<std::uint32_t>(var.name.size());
  if (length <= 4) {
    put32(name, (length << 16) | miINT8);
    name += var.name;
    name.resize(8, '\0');
  } else {
    put32(name, miINT8);
    put32(name, length);
    name += var.name;
    name.resize(8 + (length + 7) / 8 * 8, '\0');
  }
  std::string h;
  put32(h, miMATRIX);
  put32(h, static_cast<std::uint32_t>(16 + 16 + name.size() + 8 + data_bytes));
  put32(h, miUINT32);
  put32(h, 8);
  put32(h, mxDOUBLE_CLASS);
  put32(h, 0);
  put32(h, miINT32);
  put32(h, 8);
  put32(h, static_cast<std::uint32_t>(var.value.rows()));
  put32(h, static_cast<std::uint32_t>(var.value.cols()));
  h += name;
  put32(h, miDOUBLE);
  put32(h, static_cast<std::uint32_t>(data_bytes));
  return h;
}

void write_file(std::ostream& out, const std::filesystem::path& file, const std::vector<MatVariable>& vars) {
  const std::string header = file_header();
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  for (const auto& var : vars) {
    const std::string head = variable_head(file, var);
    out.write(head.data(), static_cast<std::streamsize>(head.size()));
    out.write(reinterpret_cast<const char*>(var.value.data()),
              static_cast<std::streamsize>(sizeof(double) * static_cast<std::size_t>(var.value.size())));
  }
}

}  // namespace v5

}  // namespace

void load_mat_reader() { silence_library_loggers(); }

std::vector<std::string> list_mat_variables(const std::filesystem::path& file) {
  const MatHeader header = checked_header(file);
  if (header.version == MatVersion::v5) return mat_v5::File(file, header.swapped).names();
  const std::string bytes = read_with_matio(file, [](mat_t* mat) {
    std::string out;
    for (const auto& name : variable_names(mat)) out += name + '\0';
    return out;
  });
  std::vector<std::string> names;
  for (size_t begin = 0, end; (end = bytes.find('\0', begin)) != std::string::npos; begin = end + 1)
    names.push_back(bytes.substr(begin, end - begin));
  return names;
}

Eigen::MatrixXd read_mat_matrix(const std::filesystem::path& file, const std::string& name) {
  const MatHeader header = checked_header(file);
  if (header.version == MatVersion::v5) return mat_v5::File(file, header.swapped).matrix(name);
  const std::string bytes = read_with_matio(
      file, [&](mat_t* mat) { return encoded({read_matrix_with_matio(mat, file, name)}); });
  size_t offset = 0;
  return take_matrix(bytes, offset);
}

Eigen::VectorXd read_mat_vector(const std::filesystem::path& file, const std::string& name) {
  return as_vector(file, name, read_mat_matrix(file, name));
}

namespace {

// The v7.3 files among `requests` (indices `which`, in order) through one
// child process; a crash or hang is re-read file by file to name its file.
void read_v73_vectors(const std::vector<MatVectorRequest>& requests, const std::vector<size_t>& which,
                      std::vector<std::vector<Eigen::VectorXd>>& out) {
  std::uintmax_t total_bytes = 0;
  for (const size_t i : which) total_bytes += file_size_or_zero(requests[i].file);
  const auto& first = requests[which.front()].file;
  load_matio_for(first);
  std::string bytes;
  try {
    bytes = read_isolated(first, [&] {
      std::vector<Eigen::MatrixXd> vectors;
      for (const size_t i : which) {
        const MatFile mat = open_with_matio(requests[i].file);
        for (const auto& name : requests[i].names)
          vectors.push_back(as_vector(requests[i].file, name,
                                      read_matrix_with_matio(mat.get(), requests[i].file, name)));
      }
      return encoded(vectors);
    }, total_bytes);
  } catch (const ReaderDied&) {
    for (const size_t i : which)
      for (const auto& name : requests[i].names) (void)read_mat_vector(requests[i].file, name);
    throw;  // every file read cleanly alone: report the combined failure
  }
  size_t offset = 0;
  for (const size_t i : which)
    for (size_t k = 0; k < requests[i].names.size(); ++k) out[i].push_back(take_matrix(bytes, offset));
}

}  // namespace

std::vector<std::vector<Eigen::VectorXd>> read_mat_vectors(
    const std::vector<MatVectorRequest>& requests) {
  std::vector<std::vector<Eigen::VectorXd>> out(requests.size());
  // Headers and v5 files here, in order, up to the first file that fails;
  // the v7.3 files before that one then through one child, so that the
  // error thrown is the first file's, as reading them one by one would find it.
  std::exception_ptr first_error;
  std::vector<size_t> v73;
  for (size_t i = 0; i < requests.size() && !first_error; ++i) {
    try {
      const MatHeader header = checked_header(requests[i].file);
      if (header.version != MatVersion::v5) {
        v73.push_back(i);
        continue;
      }
      const mat_v5::File file(requests[i].file, header.swapped);
      for (const auto& name : requests[i].names)
        out[i].push_back(as_vector(requests[i].file, name, file.matrix(name)));
    } catch (const Error&) {
      first_error = std::current_exception();
    }
  }
  if (!v73.empty()) read_v73_vectors(requests, v73, out);
  if (first_error) std::rethrow_exception(first_error);
  return out;
}

void write_mat(const std::filesystem::path& file, const std::vector<MatVariable>& vars,
               MatVersion version) {
  check_variables_writable(file, vars);
  if (version == MatVersion::v5) {
    write_text_atomically(file, [&](std::ostream& out) { v5::write_file(out, file, vars); });
    return;
  }
  load_matio_for(file);
  write_atomically(file, [&](const std::filesystem::path& tmp) {
    // A fixed header text: matio's default embeds the creation time, which
    // would make regenerated fixtures and tables differ byte for byte.
    mat_t* raw = matio().CreateVer(tmp.c_str(), "MATLAB 5.0 MAT-file, written by mrid", MAT_FT_MAT73);
    if (!raw) throw Error(file.string() + ": cannot create MAT file (folder missing or not writable?)");
    MatFile mat(raw);
    for (const auto& var : vars) write_variable(mat.get(), file, var);
    // Mat_Close flushes (and, for v7.3, finalises the HDF5 file): check it.
    if (matio().Close(mat.release()) != 0) throw Error(file.string() + ": write failed on close (disk full?)");
  });
}

}  // namespace mrid
