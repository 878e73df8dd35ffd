#include "app/hdf5_library.h"

#include <dlfcn.h>

#include <stdexcept>
#include <string>

namespace clothloop::app {
namespace {

Hdf5Library load() {
  const std::string name = CLOTHLOOP_HDF5_SONAME;
  void* library = dlopen(name.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!library) {
    const char* reason = dlerror();
    throw std::runtime_error("--record needs HDF5's C library " + name + ", which cannot be loaded" +
                             (reason ? std::string(": ") + reason : std::string()));
  }
  const auto symbol = [&](const char* symbol_name) {
    void* address = dlsym(library, symbol_name);
    if (!address) throw std::runtime_error("HDF5's library " + name + " has no " + symbol_name);
    return address;
  };
  const auto function = [&](auto& pointer, const char* symbol_name) {
    pointer = reinterpret_cast<std::remove_reference_t<decltype(pointer)>>(symbol(symbol_name));
  };
  // What hdf5.h's macros do before any use: start the library, and stop at a library of
  // another version than the headers (H5check_version aborts then, as with a linked HDF5).
  decltype(&::H5check_version) check_version;
  decltype(&::H5open) open;
  function(check_version, "H5check_version");
  function(open, "H5open");
  if (check_version(H5_VERS_MAJOR, H5_VERS_MINOR, H5_VERS_RELEASE) < 0 || open() < 0)
    throw std::runtime_error("HDF5's library " + name + " cannot be started");
  Hdf5Library h{};
  function(h.Eset_auto2, "H5Eset_auto2");
  function(h.Fcreate, "H5Fcreate");
  function(h.Fclose, "H5Fclose");
  function(h.Gcreate2, "H5Gcreate2");
  function(h.Gclose, "H5Gclose");
  function(h.Pcreate, "H5Pcreate");
  function(h.Pclose, "H5Pclose");
  function(h.Pset_obj_track_times, "H5Pset_obj_track_times");
  function(h.Pset_chunk, "H5Pset_chunk");
  function(h.Pset_shuffle, "H5Pset_shuffle");
  function(h.Pset_deflate, "H5Pset_deflate");
  function(h.Screate, "H5Screate");
  function(h.Screate_simple, "H5Screate_simple");
  function(h.Sselect_hyperslab, "H5Sselect_hyperslab");
  function(h.Sclose, "H5Sclose");
  function(h.Dcreate2, "H5Dcreate2");
  function(h.Dwrite, "H5Dwrite");
  function(h.Dset_extent, "H5Dset_extent");
  function(h.Dget_space, "H5Dget_space");
  function(h.Dclose, "H5Dclose");
  function(h.Tcopy, "H5Tcopy");
  function(h.Tset_size, "H5Tset_size");
  function(h.Tset_cset, "H5Tset_cset");
  function(h.Tclose, "H5Tclose");
  function(h.Acreate2, "H5Acreate2");
  function(h.Awrite, "H5Awrite");
  function(h.Aclose, "H5Aclose");
  const auto id = [&](const char* symbol_name) { return *static_cast<const hid_t*>(symbol(symbol_name)); };
  h.native_double = id("H5T_NATIVE_DOUBLE_g");
  h.native_int = id("H5T_NATIVE_INT_g");
  h.native_float = id("H5T_NATIVE_FLOAT_g");
  h.native_uint8 = id("H5T_NATIVE_UINT8_g");
  h.c_string = id("H5T_C_S1_g");
  h.group_create = id("H5P_CLS_GROUP_CREATE_ID_g");
  h.dataset_create = id("H5P_CLS_DATASET_CREATE_ID_g");
  return h;
}

}  // namespace

const Hdf5Library& hdf5() {
  static const Hdf5Library library = load();  // a failed load throws, and the next call retries
  return library;
}

}  // namespace clothloop::app
