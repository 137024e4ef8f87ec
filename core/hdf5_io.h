#pragma once

// The small HDF5 toolkit that every HDF5 reader and writer of handbench uses
// (results files, detections files, SLEAP analysis files): identifiers closed
// by scope, errors turned into hb::Error naming the file, attributes and
// datasets of the few types handbench stores, and the rules of
// docs/hdf5_schema.md "Rules" (no creation timestamps, so the same data give
// the same bytes; an empty string list stored as `<name>_count` = 0).
//
// The HDF5 C API is used rather than the C++ wrapper because it exposes the
// object-creation property that turns off creation timestamps
// (H5Pset_obj_track_times), which byte-identical outputs need, and because its
// error stack can be silenced and turned into hb::Error. Only this header and
// its .cc in core/ include <hdf5.h> besides results/ and detectors/
// (tests/core/include_matrix_test.cc).

#include <hdf5.h>

#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "core/error.h"

namespace hb::h5 {

// Owns one HDF5 identifier.
class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() { Reset(); }
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept {
    Reset();
    id_ = o.id_;
    close_ = o.close_;
    o.id_ = -1;
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void Reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = -1;
  }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

// Silences HDF5's automatic error printing (once per process); our messages
// say what failed.
void Silence();

// `id` when valid; otherwise throws "<file>: HDF5 error while <what>".
hid_t Checked(hid_t id, const std::string& file, const std::string& what);
void CheckedStatus(herr_t status, const std::string& file, const std::string& what);

// An object-creation property list with creation timestamps off.
Handle ObjectCreatePlist(hid_t cls);

// Whether every component of `path` exists under `loc` (H5Lexists alone fails
// on a missing intermediate group).
bool Exists(hid_t loc, const std::string& path);
Handle OpenGroup(hid_t file, const std::string& path, const std::string& fname);
// Opens a group, creating it and its parents (without timestamps) when missing.
Handle EnsureGroup(hid_t file, const std::string& path, const std::string& fname);
void DeleteIfExists(hid_t loc, const std::string& name);
// The names of the links in group `path` (none when it does not exist), in
// name order.
std::vector<std::string> ChildNames(hid_t file, const std::string& path, const std::string& fname);
// Throws unless `name` can be one HDF5 path component (`what` names it).
void CheckName(const std::string& what, const std::string& name);

// ---- attributes ---------------------------------------------------------------

// Writes (replacing) attribute `name` of `dims` (empty = scalar).
void WriteAttr(hid_t obj, const std::string& name, hid_t mem_type, hid_t file_type,
               const void* data, const std::vector<hsize_t>& dims, const std::string& fname);
// A variable-length UTF-8 string type.
Handle StringType();
void WriteString(hid_t obj, const std::string& name, const std::string& value,
                 const std::string& fname);
// An empty list is stored as `<name>_count` = 0 (a zero-size dataspace is not
// portable to h5py).
void WriteStrings(hid_t obj, const std::string& name, const std::vector<std::string>& values,
                  const std::string& fname);
Handle OpenAttr(hid_t obj, const std::string& name, const std::string& fname);
// A string attribute (fixed or variable length; `<name>_count` = 0 reads as
// empty). Throws naming `fname` and the attribute when it is absent or not a
// string.
std::vector<std::string> ReadStrings(hid_t obj, const std::string& name, const std::string& fname);
std::string ReadString(hid_t obj, const std::string& name, const std::string& fname);
// A dataset of strings (fixed or variable length), as h5py writes a list of
// str or bytes.
std::vector<std::string> ReadStringDataset(hid_t loc, const std::string& name,
                                           const std::string& fname);

template <typename T>
hid_t NativeType() {
  static_assert(std::is_same_v<T, double> || std::is_same_v<T, uint8_t> ||
                    std::is_same_v<T, int64_t> || std::is_same_v<T, uint64_t>,
                "handbench stores float64, uint8, int64 and uint64 values");
  if constexpr (std::is_same_v<T, double>) return H5T_NATIVE_DOUBLE;
  if constexpr (std::is_same_v<T, uint8_t>) return H5T_NATIVE_UINT8;
  if constexpr (std::is_same_v<T, int64_t>) return H5T_NATIVE_INT64;
  if constexpr (std::is_same_v<T, uint64_t>) return H5T_NATIVE_UINT64;
}
template <typename T>
hid_t FileType() {
  if constexpr (std::is_same_v<T, double>) return H5T_IEEE_F64LE;
  if constexpr (std::is_same_v<T, uint8_t>) return H5T_STD_U8LE;
  if constexpr (std::is_same_v<T, int64_t>) return H5T_STD_I64LE;
  if constexpr (std::is_same_v<T, uint64_t>) return H5T_STD_U64LE;
}

// A scalar number attribute: double as float64, uint64_t as uint64, any other
// integer as int64.
template <typename T>
void WriteNumber(hid_t obj, const std::string& name, T value, const std::string& fname) {
  if constexpr (std::is_same_v<T, double> || std::is_same_v<T, uint64_t>) {
    WriteAttr(obj, name, NativeType<T>(), FileType<T>(), &value, {}, fname);
  } else {
    const int64_t v = value;
    WriteAttr(obj, name, H5T_NATIVE_INT64, H5T_STD_I64LE, &v, {}, fname);
  }
}

// A number attribute holding one value of a numeric class (read as T by
// HDF5's conversion). Throws naming the attribute otherwise.
template <typename T>
T ReadNumber(hid_t obj, const std::string& name, const std::string& fname);
extern template double ReadNumber<double>(hid_t, const std::string&, const std::string&);
extern template int64_t ReadNumber<int64_t>(hid_t, const std::string&, const std::string&);
extern template uint64_t ReadNumber<uint64_t>(hid_t, const std::string&, const std::string&);

// An optional int64 attribute (`absent` when it is not there).
int64_t ReadOptionalInt(hid_t obj, const std::string& name, int64_t absent,
                        const std::string& fname);

// ---- datasets -------------------------------------------------------------------

// Writes (replacing) a dataset of `dims` without timestamps; `units` (when not
// empty) as its `units` attribute.
template <typename T>
void WriteDataset(hid_t loc, const std::string& name, const std::vector<hsize_t>& dims,
                  const T* data, const std::string& units, const std::string& fname);
// Reads a whole numeric dataset; its stored class must be T's (floating point
// for double, integer otherwise: HDF5 would convert silently), and it must
// hold at most 2^31 values (a larger one is taken for damage). `dims_out`
// receives its shape.
template <typename T>
std::vector<T> ReadDataset(hid_t loc, const std::string& name, std::vector<hsize_t>* dims_out,
                           const std::string& fname);
#define HB_H5_DECLARE(T)                                                                     \
  extern template void WriteDataset<T>(hid_t, const std::string&, const std::vector<hsize_t>&, \
                                       const T*, const std::string&, const std::string&);      \
  extern template std::vector<T> ReadDataset<T>(hid_t, const std::string&,                     \
                                                std::vector<hsize_t>*, const std::string&);
HB_H5_DECLARE(double)
HB_H5_DECLARE(uint8_t)
HB_H5_DECLARE(int64_t)
HB_H5_DECLARE(uint64_t)
#undef HB_H5_DECLARE

// Opens dataset `name` under `loc`; throws naming it when it is absent.
Handle OpenDataset(hid_t loc, const std::string& name, const std::string& fname);
// The shape of an open dataset.
std::vector<hsize_t> ShapeOf(hid_t dataset, const std::string& name, const std::string& fname);
// The shape of dataset `name` under `loc` (throws when it is absent).
std::vector<hsize_t> DatasetShape(hid_t loc, const std::string& name, const std::string& fname);
// "2x3x4".
std::string ShapeText(const std::vector<hsize_t>& dims);
// Throws "<fname>: dataset '<what>' has shape AxB, expected CxD".
void ExpectDims(const std::vector<hsize_t>& dims, const std::vector<hsize_t>& expected,
                const std::string& fname, const std::string& what);

}  // namespace hb::h5
