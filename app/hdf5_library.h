// HDF5's C library, loaded when the first recording starts (`--record`, app/episode_recorder.h)
// instead of linked: linking it loads HDF5 and the 35 libraries it needs (curl, GnuTLS,
// Kerberos, ...) into every clothloop process, 6.6 MB resident before anything is done, for
// a feature most runs do not use (docs/performance.md "Peak memory of `clothloop run`").
#pragma once

#include <hdf5.h>

namespace clothloop::app {

/// The HDF5 functions and predefined ids the recorder uses, resolved in the library the build
/// found (its SONAME, CLOTHLOOP_HDF5_SONAME). Use these instead of hdf5.h's functions and of
/// its macros for predefined types and classes, which name the library's globals.
struct Hdf5Library {
  decltype(&::H5Eset_auto2) Eset_auto2;
  decltype(&::H5Fcreate) Fcreate;
  decltype(&::H5Fclose) Fclose;
  decltype(&::H5Gcreate2) Gcreate2;
  decltype(&::H5Gclose) Gclose;
  decltype(&::H5Pcreate) Pcreate;
  decltype(&::H5Pclose) Pclose;
  decltype(&::H5Pset_obj_track_times) Pset_obj_track_times;
  decltype(&::H5Pset_chunk) Pset_chunk;
  decltype(&::H5Pset_shuffle) Pset_shuffle;
  decltype(&::H5Pset_deflate) Pset_deflate;
  decltype(&::H5Screate) Screate;
  decltype(&::H5Screate_simple) Screate_simple;
  decltype(&::H5Sselect_hyperslab) Sselect_hyperslab;
  decltype(&::H5Sclose) Sclose;
  decltype(&::H5Dcreate2) Dcreate2;
  decltype(&::H5Dwrite) Dwrite;
  decltype(&::H5Dset_extent) Dset_extent;
  decltype(&::H5Dget_space) Dget_space;
  decltype(&::H5Dclose) Dclose;
  decltype(&::H5Tcopy) Tcopy;
  decltype(&::H5Tset_size) Tset_size;
  decltype(&::H5Tset_cset) Tset_cset;
  decltype(&::H5Tclose) Tclose;
  decltype(&::H5Acreate2) Acreate2;
  decltype(&::H5Awrite) Awrite;
  decltype(&::H5Aclose) Aclose;

  // hdf5.h's H5T_NATIVE_DOUBLE, H5T_NATIVE_INT, H5T_NATIVE_FLOAT, H5T_NATIVE_UINT8, H5T_C_S1,
  // H5P_GROUP_CREATE and H5P_DATASET_CREATE, read after H5open().
  hid_t native_double, native_int, native_float, native_uint8, c_string, group_create, dataset_create;
};

/// The library, loaded and checked against the headers' version on the first call (thread-safe;
/// it stays loaded). Throws std::runtime_error naming the library when it cannot be loaded or
/// lacks a function.
const Hdf5Library& hdf5();

}  // namespace clothloop::app
