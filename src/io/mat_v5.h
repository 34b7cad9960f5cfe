// MAT v5 files (MATLAB's level-5 format: `save -v6`, and `-v7`, whose
// variables are zlib-compressed elements) read by mrid itself, in its own
// process. Bench traces are real numeric matrices; matio read them too, but
// loading it (HDF5 and ~30 libraries under it) cost ~7 ms per command, and as
// it can crash on a corrupt file it ran in a child process, ~10 % of a batch
// campaign's CPU. Here every size is checked against the bytes that hold it,
// so a corrupt file ends in an mrid::Error naming it, never in a crash or a
// huge allocation (fuzz/fuzz_mat). v7.3 (HDF5) files stay with matio (io/mat.h).
#pragma once
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"

namespace mrid::mat_v5 {

// What a variable of MATLAB class `class_code` (the MAT format's numbering,
// which matio's enum shares) with these flags is when it is not a real
// numeric matrix ("a struct", "complex", …), or "" when it is one.
std::string kind_of(int class_code, bool complex, bool logical);

// "FILE: variable 'NAME'", how errors about a variable begin.
std::string variable_label(const std::filesystem::path& file, const std::string& name);

// Throws mrid::Error naming file and variable unless `kind` is "" (see
// kind_of) and the variable has at most 2 dimensions.
void check_real_matrix(const std::filesystem::path& file, const std::string& name, const std::string& kind,
                       const std::vector<std::int64_t>& dims);

// The error for a variable the file does not have, listing those it has.
Error missing_variable(const std::filesystem::path& file, const std::string& name,
                       const std::vector<std::string>& present);

class File {
 public:
  // Reads the whole file and indexes its variables. `swapped`: written in the
  // other byte order than this machine's (the header's "MI"). Throws
  // mrid::Error naming the file when an element does not fit in it.
  File(std::filesystem::path path, bool swapped);

  // The variables' names, in file order.
  std::vector<std::string> names() const;

  // The first variable called `name` as doubles (any real numeric class;
  // exact but for 64-bit integers beyond 2^53, which round to the nearest). Errors name the file and the variable: missing (with
  // the variables present), not a real numeric matrix (complex, logical,
  // char, sparse, cell, struct, …), more than 2 dimensions, or corrupt.
  Eigen::MatrixXd matrix(const std::string& name) const;

 private:
  struct Entry {
    std::string name;
    std::size_t begin = 0, end = 0;  // the element's data, after its tag
    bool compressed = false;
  };
  // The miMATRIX element's content (after its tag): a view of the file's
  // bytes, or of `storage`, into which a compressed one is inflated (at most
  // `limit` bytes of it: the header is enough for a name).
  std::string_view content(const Entry& entry, std::size_t limit, std::string& storage) const;

  std::filesystem::path path_;
  bool swapped_;
  std::string bytes_;
  std::vector<Entry> entries_;
};

}  // namespace mrid::mat_v5
