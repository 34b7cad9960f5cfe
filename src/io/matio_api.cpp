#include "io/matio_api.h"

#include <dlfcn.h>

#include <string>

#include "core/error.h"

#ifndef MRID_MATIO_SONAME
#error "MRID_MATIO_SONAME (matio's shared library name, e.g. libmatio.so.11) is set by CMake"
#endif

namespace mrid {

namespace {

template <typename Function>
void resolve(void* library, const char* symbol, Function& out) {
  void* address = ::dlsym(library, symbol);
  if (!address)
    throw Error(std::string(MRID_MATIO_SONAME) + ": has no symbol " + symbol +
                " (a matio or HDF5 other than the one mrid was built with?)");
  out = reinterpret_cast<Function>(address);
}

MatioApi load() {
  // RTLD_LOCAL: matio's and HDF5's symbols stay out of the global namespace;
  // dlsym on the handle still finds HDF5's, a dependency of matio.
  void* library = ::dlopen(MRID_MATIO_SONAME, RTLD_NOW | RTLD_LOCAL);
  if (!library) {
    const char* why = ::dlerror();
    throw Error(std::string("cannot load matio, the MAT-file library (") + MRID_MATIO_SONAME +
                "): " + (why ? why : "unknown error") + "; install Debian's libmatio11");
  }
  MatioApi api{};
  resolve(library, "Mat_LogInitFunc", api.LogInitFunc);
  resolve(library, "Mat_Open", api.Open);
  resolve(library, "Mat_CreateVer", api.CreateVer);
  resolve(library, "Mat_Close", api.Close);
  resolve(library, "Mat_Rewind", api.Rewind);
  resolve(library, "Mat_VarReadNextInfo", api.VarReadNextInfo);
  resolve(library, "Mat_VarReadInfo", api.VarReadInfo);
  resolve(library, "Mat_VarRead", api.VarRead);
  resolve(library, "Mat_VarFree", api.VarFree);
  resolve(library, "Mat_VarCreate", api.VarCreate);
  resolve(library, "Mat_VarWrite", api.VarWrite);
  resolve(library, "Mat_SizeOfClass", api.SizeOfClass);
  resolve(library, "H5open", api.h5_open);
  resolve(library, "H5Eset_auto2", api.h5_set_error_printing);
  resolve(library, "H5Fopen", api.h5_file_open);
  resolve(library, "H5Fclose", api.h5_file_close);
  // Never dlclose'd: matio's and HDF5's state lives as long as the process.
  return api;
}

}  // namespace

const MatioApi& matio() {
  static const MatioApi api = load();
  return api;
}

}  // namespace mrid
