// matio (and HDF5 under it) loaded on first use instead of at every start.
// Debian's HDF5 depends on curl, gnutls, krb5 and ldap: ~30 shared libraries
// whose loading took 7 of the 12 ms `mrid --version` spent starting, for
// every command, including those that never touch a .mat file (`mrid tables`
// writes its .mat tables itself, see write_mat). The declarations come from
// matio's and HDF5's headers, so a signature change fails to compile.
#pragma once
#include <hdf5.h>
#include <matio.h>

namespace mrid {

struct MatioApi {
  decltype(&::Mat_LogInitFunc) LogInitFunc;
  decltype(&::Mat_Open) Open;
  decltype(&::Mat_CreateVer) CreateVer;
  decltype(&::Mat_Close) Close;
  decltype(&::Mat_Rewind) Rewind;
  decltype(&::Mat_VarReadNextInfo) VarReadNextInfo;
  decltype(&::Mat_VarReadInfo) VarReadInfo;
  decltype(&::Mat_VarRead) VarRead;
  decltype(&::Mat_VarFree) VarFree;
  decltype(&::Mat_VarCreate) VarCreate;
  decltype(&::Mat_VarWrite) VarWrite;
  decltype(&::Mat_SizeOfClass) SizeOfClass;
  decltype(&::H5open) h5_open;
  decltype(&::H5Eset_auto2) h5_set_error_printing;
  decltype(&::H5Fopen) h5_file_open;
  decltype(&::H5Fclose) h5_file_close;
};

// Loads matio the first time (thread-safe); throws mrid::Error naming the
// library when it cannot be loaded. Call it before forking readers, so the
// children inherit the loaded, initialised libraries.
const MatioApi& matio();

}  // namespace mrid
