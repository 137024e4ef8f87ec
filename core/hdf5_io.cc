#include "core/hdf5_io.h"

#include <algorithm>
#include <functional>

namespace hb::h5 {

void Silence() {
  static const bool once = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)once;
}

hid_t Checked(hid_t id, const std::string& file, const std::string& what) {
  if (id < 0) HB_THROW(file, ": HDF5 error while ", what);
  return id;
}

void CheckedStatus(herr_t status, const std::string& file, const std::string& what) {
  if (status < 0) HB_THROW(file, ": HDF5 error while ", what);
}

Handle ObjectCreatePlist(hid_t cls) {
  Handle p(H5Pcreate(cls), H5Pclose);
  H5Pset_obj_track_times(p.get(), 0);
  return p;
}

bool Exists(hid_t loc, const std::string& path) {
  size_t pos = 0;
  while (true) {
    pos = path.find('/', pos + 1);
    const std::string prefix = path.substr(0, pos);
    if (!prefix.empty() && prefix != "/" && H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0)
      return false;
    if (pos == std::string::npos) return true;
  }
}

Handle OpenGroup(hid_t file, const std::string& path, const std::string& fname) {
  if (!Exists(file, path)) HB_THROW(fname, ": no group '", path, "'");
  return Handle(Checked(H5Gopen2(file, path.c_str(), H5P_DEFAULT), fname, "opening " + path),
                H5Gclose);
}

Handle EnsureGroup(hid_t file, const std::string& path, const std::string& fname) {
  if (Exists(file, path)) return OpenGroup(file, path, fname);
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Handle gcpl = ObjectCreatePlist(H5P_GROUP_CREATE);
  return Handle(Checked(H5Gcreate2(file, path.c_str(), lcpl.get(), gcpl.get(), H5P_DEFAULT), fname,
                        "creating group " + path),
                H5Gclose);
}

void DeleteIfExists(hid_t loc, const std::string& name) {
  if (H5Lexists(loc, name.c_str(), H5P_DEFAULT) > 0) H5Ldelete(loc, name.c_str(), H5P_DEFAULT);
}

std::vector<std::string> ChildNames(hid_t file, const std::string& path, const std::string& fname) {
  std::vector<std::string> names;
  if (!Exists(file, path)) return names;
  Handle g = OpenGroup(file, path, fname);
  H5G_info_t info;
  CheckedStatus(H5Gget_info(g.get(), &info), fname, "listing " + path);
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t n = H5Lget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0,
                                         H5P_DEFAULT);
    if (n < 0) HB_THROW(fname, ": HDF5 error while listing ", path);
    std::string name(n, '\0');
    H5Lget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), n + 1,
                       H5P_DEFAULT);
    names.push_back(name);
  }
  return names;
}

void CheckName(const std::string& what, const std::string& name) {
  if (name.empty() || name.find('/') != std::string::npos || name == "." || name == "..")
    HB_THROW(what, " '", name, "' cannot be an HDF5 group name (empty, '/', '.' or '..')");
}

// ---- attributes ---------------------------------------------------------------

void WriteAttr(hid_t obj, const std::string& name, hid_t mem_type, hid_t file_type,
               const void* data, const std::vector<hsize_t>& dims, const std::string& fname) {
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  Handle space(dims.empty() ? H5Screate(H5S_SCALAR)
                            : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
               H5Sclose);
  Handle attr(Checked(H5Acreate2(obj, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                                 H5P_DEFAULT),
                      fname, "creating attribute " + name),
              H5Aclose);
  CheckedStatus(H5Awrite(attr.get(), mem_type, data), fname, "writing attribute " + name);
}

Handle StringType() {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}

void WriteString(hid_t obj, const std::string& name, const std::string& value,
                 const std::string& fname) {
  Handle t = StringType();
  const char* p = value.c_str();
  WriteAttr(obj, name, t.get(), t.get(), &p, {}, fname);
}

void WriteStrings(hid_t obj, const std::string& name, const std::vector<std::string>& values,
                  const std::string& fname) {
  Handle t = StringType();
  std::vector<const char*> ptrs;
  for (const std::string& s : values) ptrs.push_back(s.c_str());
  if (ptrs.empty()) {
    const int64_t zero = 0;
    WriteAttr(obj, name + "_count", H5T_NATIVE_INT64, H5T_STD_I64LE, &zero, {}, fname);
    return;
  }
  if (H5Aexists(obj, (name + "_count").c_str()) > 0) H5Adelete(obj, (name + "_count").c_str());
  WriteAttr(obj, name, t.get(), t.get(), ptrs.data(), {ptrs.size()}, fname);
}

Handle OpenAttr(hid_t obj, const std::string& name, const std::string& fname) {
  if (H5Aexists(obj, name.c_str()) <= 0) HB_THROW(fname, ": missing attribute '", name, "'");
  return Handle(Checked(H5Aopen(obj, name.c_str(), H5P_DEFAULT), fname, "opening attribute " + name),
                H5Aclose);
}

namespace {

// The strings of an attribute or dataset of type `ftype` and extent `space`;
// `read(mem_type, buffer)` reads them. Fixed-length strings end at their
// first NUL (h5py pads with NULs).
std::vector<std::string> ReadStringValues(hid_t ftype, hid_t space,
                                          const std::function<herr_t(hid_t, void*)>& read,
                                          const std::string& what, const std::string& fname) {
  if (H5Tget_class(ftype) != H5T_STRING) HB_THROW(fname, ": ", what, " does not hold strings");
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  if (n < 0) HB_THROW(fname, ": HDF5 error while reading ", what);
  std::vector<std::string> out;
  if (H5Tis_variable_str(ftype) > 0) {
    // The stored character set (HDF5 does not convert ASCII to UTF-8; h5py
    // stores Python bytes as ASCII).
    Handle t(H5Tcopy(ftype), H5Tclose);
    std::vector<char*> ptrs(std::max<hssize_t>(n, 1), nullptr);
    CheckedStatus(read(t.get(), ptrs.data()), fname, "reading " + what);
    for (hssize_t i = 0; i < n; ++i) out.emplace_back(ptrs[i] ? ptrs[i] : "");
    H5Dvlen_reclaim(t.get(), space, H5P_DEFAULT, ptrs.data());
    return out;
  }
  const size_t size = H5Tget_size(ftype);
  if (size == 0) HB_THROW(fname, ": ", what, " has strings of size 0");
  // The stored type itself (its padding kept: a NUL-terminated copy of the
  // same size would drop the last character of a full NUL-padded string).
  Handle t(H5Tcopy(ftype), H5Tclose);
  std::vector<char> buffer(static_cast<size_t>(std::max<hssize_t>(n, 1)) * size, '\0');
  CheckedStatus(read(t.get(), buffer.data()), fname, "reading " + what);
  for (hssize_t i = 0; i < n; ++i) {
    const char* s = buffer.data() + i * size;
    out.emplace_back(s, std::find(s, s + size, '\0'));
  }
  return out;
}

}  // namespace

std::vector<std::string> ReadStrings(hid_t obj, const std::string& name, const std::string& fname) {
  if (H5Aexists(obj, (name + "_count").c_str()) > 0) return {};
  Handle attr = OpenAttr(obj, name, fname);
  Handle space(H5Aget_space(attr.get()), H5Sclose);
  Handle ftype(H5Aget_type(attr.get()), H5Tclose);
  return ReadStringValues(
      ftype.get(), space.get(), [&](hid_t mem, void* buf) { return H5Aread(attr.get(), mem, buf); },
      "attribute '" + name + "'", fname);
}

std::string ReadString(hid_t obj, const std::string& name, const std::string& fname) {
  const std::vector<std::string> v = ReadStrings(obj, name, fname);
  if (v.size() != 1) HB_THROW(fname, ": attribute '", name, "' is not a single string");
  return v[0];
}

std::vector<std::string> ReadStringDataset(hid_t loc, const std::string& name,
                                           const std::string& fname) {
  Handle ds = OpenDataset(loc, name, fname);
  Handle space(H5Dget_space(ds.get()), H5Sclose);
  Handle ftype(H5Dget_type(ds.get()), H5Tclose);
  return ReadStringValues(
      ftype.get(), space.get(),
      [&](hid_t mem, void* buf) { return H5Dread(ds.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf); },
      "dataset '" + name + "'", fname);
}

template <typename T>
T ReadNumber(hid_t obj, const std::string& name, const std::string& fname) {
  Handle attr = OpenAttr(obj, name, fname);
  Handle space(H5Aget_space(attr.get()), H5Sclose);
  Handle ftype(H5Aget_type(attr.get()), H5Tclose);
  const H5T_class_t cls = H5Tget_class(ftype.get());
  if ((cls != H5T_FLOAT && cls != H5T_INTEGER) || H5Sget_simple_extent_npoints(space.get()) != 1)
    HB_THROW(fname, ": attribute '", name, "' is not one number");
  T value{};
  CheckedStatus(H5Aread(attr.get(), NativeType<T>(), &value), fname, "reading attribute " + name);
  return value;
}
template double ReadNumber<double>(hid_t, const std::string&, const std::string&);
template int64_t ReadNumber<int64_t>(hid_t, const std::string&, const std::string&);
template uint64_t ReadNumber<uint64_t>(hid_t, const std::string&, const std::string&);

int64_t ReadOptionalInt(hid_t obj, const std::string& name, int64_t absent,
                        const std::string& fname) {
  if (H5Aexists(obj, name.c_str()) <= 0) return absent;
  return ReadNumber<int64_t>(obj, name, fname);
}

// ---- datasets -------------------------------------------------------------------

template <typename T>
void WriteDataset(hid_t loc, const std::string& name, const std::vector<hsize_t>& dims,
                  const T* data, const std::string& units, const std::string& fname) {
  DeleteIfExists(loc, name);
  hsize_t total = 1;
  for (hsize_t d : dims) total *= d;
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Handle dcpl = ObjectCreatePlist(H5P_DATASET_CREATE);
  Handle ds(Checked(H5Dcreate2(loc, name.c_str(), FileType<T>(), space.get(), H5P_DEFAULT,
                               dcpl.get(), H5P_DEFAULT),
                    fname, "creating dataset " + name),
            H5Dclose);
  if (total > 0)
    CheckedStatus(H5Dwrite(ds.get(), NativeType<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data), fname,
                  "writing dataset " + name);
  if (!units.empty()) WriteString(ds.get(), "units", units, fname);
}

Handle OpenDataset(hid_t loc, const std::string& name, const std::string& fname) {
  if (H5Lexists(loc, name.c_str(), H5P_DEFAULT) <= 0)
    HB_THROW(fname, ": missing dataset '", name, "'");
  return Handle(Checked(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), fname, "opening dataset " + name),
                H5Dclose);
}

std::vector<hsize_t> DatasetShape(hid_t loc, const std::string& name, const std::string& fname) {
  return ShapeOf(OpenDataset(loc, name, fname).get(), name, fname);
}

std::vector<hsize_t> ShapeOf(hid_t ds, const std::string& name, const std::string& fname) {
  Handle space(H5Dget_space(ds), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) HB_THROW(fname, ": HDF5 error while reading the shape of dataset '", name, "'");
  std::vector<hsize_t> dims(rank);
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

template <typename T>
std::vector<T> ReadDataset(hid_t loc, const std::string& name, std::vector<hsize_t>* dims_out,
                           const std::string& fname) {
  Handle ds = OpenDataset(loc, name, fname);
  const std::vector<hsize_t> dims = ShapeOf(ds.get(), name, fname);
  {
    Handle type(H5Dget_type(ds.get()), H5Tclose);
    const H5T_class_t cls = H5Tget_class(type.get());
    const bool want_float = std::is_same_v<T, double>;
    const H5T_class_t want = want_float ? H5T_FLOAT : H5T_INTEGER;
    if (cls != want)
      HB_THROW(fname, ": dataset '", name, "' holds ",
               cls == H5T_FLOAT     ? "floating-point"
               : cls == H5T_INTEGER ? "integer"
               : cls == H5T_STRING  ? "string"
                                    : "non-numeric",
               " values, expected ", want_float ? "floating-point" : "integer");
  }
  // Bounded before allocating: 2^31 values (16 GiB of doubles).
  constexpr hsize_t kMaxValues = hsize_t{1} << 31;
  hsize_t total = 1;
  for (hsize_t d : dims) {
    if (d != 0 && total > kMaxValues / d)
      HB_THROW(fname, ": dataset '", name, "' is larger than 2^31 values; the file is damaged");
    total *= d;
  }
  std::vector<T> out(total);
  if (total > 0)
    CheckedStatus(H5Dread(ds.get(), NativeType<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()),
                  fname, "reading dataset " + name);
  if (dims_out) *dims_out = dims;
  return out;
}

#define HB_H5_DEFINE(T)                                                                     \
  template void WriteDataset<T>(hid_t, const std::string&, const std::vector<hsize_t>&,      \
                                const T*, const std::string&, const std::string&);           \
  template std::vector<T> ReadDataset<T>(hid_t, const std::string&, std::vector<hsize_t>*,   \
                                         const std::string&);
HB_H5_DEFINE(double)
HB_H5_DEFINE(uint8_t)
HB_H5_DEFINE(int64_t)
HB_H5_DEFINE(uint64_t)
#undef HB_H5_DEFINE

std::string ShapeText(const std::vector<hsize_t>& dims) {
  std::string s;
  for (hsize_t d : dims) s += StrCat(s.empty() ? "" : "x", d);
  return s.empty() ? "scalar" : s;
}

void ExpectDims(const std::vector<hsize_t>& dims, const std::vector<hsize_t>& expected,
                const std::string& fname, const std::string& what) {
  if (dims != expected)
    HB_THROW(fname, ": dataset '", what, "' has shape ", ShapeText(dims), ", expected ",
             ShapeText(expected));
}

}  // namespace hb::h5
