// MATLAB .mat files: the bench's traces (C1V, C2V) and the lookup tables
// controllers `load` (DataLookup.mat, CurrentLookup.mat). v5 and v7 files
// are read (io/mat_v5.h) and v5 files written by mrid itself, byte for byte
// as matio writes them; v7.3 (HDF5) files are read and written through
// matio, loaded on first use (io/matio_api.h), and read in a child process.
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace mrid {

enum class MatVersion { v5, v73 };

// A named real double matrix, stored column-major like MATLAB.
struct MatVariable {
  std::string name;
  Eigen::MatrixXd value;
};

// Names of all variables in the file. Throws mrid::Error naming the file when it
// is missing, empty, truncated or not a MAT file.
std::vector<std::string> list_mat_variables(const std::filesystem::path& file);

// Reads one real numeric variable (any numeric class, converted to double).
// Throws mrid::Error naming the file and the variable; when the variable is
// missing the message lists the variables the file does have.
Eigen::MatrixXd read_mat_matrix(const std::filesystem::path& file, const std::string& name);

// Reads a vector variable (1×N or N×1) as a column vector.
Eigen::VectorXd read_mat_vector(const std::filesystem::path& file, const std::string& name);

// Several vectors from each of several files, in the order asked. Each call
// above reads a v7.3 file in a child process of its own (see read_with_matio
// in mat.cpp); starting one costs milliseconds, so a campaign's v7.3 files
// are read through one child here. Throws mrid::Error for the first file
// that fails, naming it, exactly as reading the files one by one would.
struct MatVectorRequest {
  std::filesystem::path file;
  std::vector<std::string> names;
};
std::vector<std::vector<Eigen::VectorXd>> read_mat_vectors(
    const std::vector<MatVectorRequest>& requests);

// Loads and initialises matio now, if it is not yet (io/matio_api.h). A
// process that forks workers which may read v7.3 files calls it first, so
// that the workers inherit the loaded library instead of each loading it (~7 ms).
// Throws mrid::Error when matio cannot be loaded.
void load_mat_reader();

// Writes all variables atomically (temporary file + rename).
void write_mat(const std::filesystem::path& file, const std::vector<MatVariable>& vars,
               MatVersion version = MatVersion::v5);

}  // namespace mrid
