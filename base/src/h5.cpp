#include "rheobed/base/h5.hpp"

#include <system_error>

namespace rheobed::base::h5 {
namespace {

[[noreturn]] void fail(const std::string& what) {
  throw Error(what);
}

hid_t check(hid_t id, const std::string& what) {
  if (id < 0) fail(what);
  return id;
}

void check_status(herr_t status, const std::string& what) {
  if (status < 0) fail(what);
}

template <typename T>
hid_t file_type() {
  if constexpr (std::is_same_v<T, double>) return H5T_IEEE_F64LE;
  if constexpr (std::is_same_v<T, std::int64_t>) return H5T_STD_I64LE;
  if constexpr (std::is_same_v<T, unsigned char>) return H5T_STD_U8LE;
}

template <typename T>
hid_t memory_type() {
  if constexpr (std::is_same_v<T, double>) return H5T_NATIVE_DOUBLE;
  if constexpr (std::is_same_v<T, std::int64_t>) return H5T_NATIVE_INT64;
  if constexpr (std::is_same_v<T, unsigned char>) return H5T_NATIVE_UCHAR;
}

Handle open_attribute(hid_t object, const std::string& name) {
  return {check(H5Aopen(object, name.c_str(), H5P_DEFAULT), "missing attribute " + name), H5Aclose};
}

template <typename T>
void write_array_attribute(hid_t object, const std::string& name, hid_t ftype, hid_t mtype,
                           const std::vector<T>& v, bool scalar) {
  const hsize_t n = v.size();
  Handle space(check(scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr), "space " + name),
               H5Sclose);
  Handle a(check(H5Acreate2(object, name.c_str(), ftype, space, H5P_DEFAULT, H5P_DEFAULT),
                 "cannot create attribute " + name),
           H5Aclose);
  if (!v.empty()) check_status(H5Awrite(a, mtype, v.data()), "cannot write attribute " + name);
}

template <typename T>
std::vector<T> read_array_attribute(hid_t object, const std::string& name, hid_t mtype, H5T_class_t cls,
                                    const char* kind) {
  Handle a = open_attribute(object, name);
  Handle type(check(H5Aget_type(a), "type of " + name), H5Tclose);
  const H5T_class_t c = H5Tget_class(type);
  if (c != cls && !(cls == H5T_FLOAT && c == H5T_INTEGER)) fail("attribute " + name + " is not " + kind);
  Handle space(check(H5Aget_space(a), "space " + name), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  if (n < 0) fail("space " + name);
  std::vector<T> v(static_cast<std::size_t>(n));
  if (n > 0) check_status(H5Aread(a, mtype, v.data()), "cannot read attribute " + name);
  return v;
}

}  // namespace

Handle open_file_readonly(const std::filesystem::path& path) {
  return {check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "not a readable HDF5 file"), H5Fclose};
}

Handle open_file_readwrite(const std::filesystem::path& path) {
  return {check(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), "cannot open for writing"), H5Fclose};
}

bool is_hdf5(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return false;
  return H5Fis_hdf5(path.c_str()) > 0;
}

Handle create_group(hid_t parent, const std::string& name) {
  return {check(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                "cannot create group " + name),
          H5Gclose};
}

Handle open_group(hid_t parent, const std::string& name) {
  if (!exists(parent, name)) fail("missing group " + name);
  return {check(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), "cannot open group " + name), H5Gclose};
}

bool exists(hid_t parent, const std::string& path) {
  // H5Lexists needs every intermediate link to exist: walk the components.
  std::string sofar;
  std::size_t start = 0;
  if (!path.empty() && path[0] == '/') sofar = "/", start = 1;
  while (start <= path.size()) {
    const std::size_t slash = path.find('/', start);
    const std::string part =
        path.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    if (!part.empty()) {
      sofar += (sofar.empty() || sofar == "/" ? "" : "/") + part;
      if (H5Lexists(parent, sofar.c_str(), H5P_DEFAULT) <= 0) return false;
    }
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  return !sofar.empty();
}

template <typename T>
void write_dataset(hid_t parent, const std::string& name, const std::vector<hsize_t>& dims, const T* data,
                   const std::string& unit) {
  Handle space(check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), "space " + name),
               H5Sclose);
  Handle set(
      check(H5Dcreate2(parent, name.c_str(), file_type<T>(), space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
            "cannot create dataset " + name),
      H5Dclose);
  hsize_t n = 1;
  for (hsize_t d : dims) n *= d;
  if (n > 0)
    check_status(H5Dwrite(set, memory_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
                 "cannot write dataset " + name);
  if (!unit.empty()) write_attribute(set, "unit", unit);
}

template <typename T>
std::vector<T> read_dataset(hid_t parent, const std::string& name, std::vector<hsize_t>* dims) {
  if (!exists(parent, name)) fail("missing dataset " + name);
  Handle set(check(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), "cannot open dataset " + name), H5Dclose);
  Handle type(check(H5Dget_type(set), "type of " + name), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type);
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) fail("dataset " + name + " is not numeric");
  Handle space(check(H5Dget_space(set), "space " + name), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0) fail("space " + name);
  std::vector<hsize_t> d(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space, d.data(), nullptr);
  hsize_t n = 1;
  for (hsize_t x : d) n *= x;
  std::vector<T> v(static_cast<std::size_t>(n));
  if (n > 0)
    check_status(
        H5Dread(set, memory_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()),
        "cannot read dataset " + name + " as " + (std::is_same_v<T, double> ? "float64" : "integers"));
  if (dims) *dims = d;
  return v;
}

template void write_dataset<double>(hid_t, const std::string&, const std::vector<hsize_t>&, const double*,
                                    const std::string&);
template void write_dataset<std::int64_t>(hid_t, const std::string&, const std::vector<hsize_t>&,
                                          const std::int64_t*, const std::string&);
template void write_dataset<unsigned char>(hid_t, const std::string&, const std::vector<hsize_t>&,
                                           const unsigned char*, const std::string&);
template std::vector<double> read_dataset<double>(hid_t, const std::string&, std::vector<hsize_t>*);
template std::vector<std::int64_t> read_dataset<std::int64_t>(hid_t, const std::string&,
                                                              std::vector<hsize_t>*);
template std::vector<unsigned char> read_dataset<unsigned char>(hid_t, const std::string&,
                                                                std::vector<hsize_t>*);

std::vector<double> read_vector(hid_t parent, const std::string& name) {
  std::vector<hsize_t> dims;
  std::vector<double> v = read_dataset<double>(parent, name, &dims);
  if (dims.size() != 1) fail("dataset " + name + " is not 1-D");
  return v;
}

void write_attribute(hid_t object, const std::string& name, double value) {
  write_array_attribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, std::vector<double>{value}, true);
}

void write_attribute(hid_t object, const std::string& name, long long value) {
  write_array_attribute(object, name, H5T_STD_I64LE, H5T_NATIVE_LLONG, std::vector<long long>{value}, true);
}

void write_attribute(hid_t object, const std::string& name, const std::vector<double>& values) {
  write_array_attribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values, false);
}

void write_attribute(hid_t object, const std::string& name, const std::vector<long long>& values) {
  write_array_attribute(object, name, H5T_STD_I64LE, H5T_NATIVE_LLONG, values, false);
}

void write_attribute(hid_t object, const std::string& name, const char* value) {
  write_attribute(object, name, std::string(value));
}

void write_attribute(hid_t object, const std::string& name, const std::string& value) {
  // A fixed-length string lives in the object header, whose attributes the file format (the earliest,
  // atomic_file.cpp) caps at 64 KB: the input hashes of 640 frames (~100 bytes each) did not fit. A long
  // string is written variable-length, its text in the global heap (read_string_attribute reads both).
  const bool variable = value.size() > kLongStringAttribute;
  Handle type(check(H5Tcopy(H5T_C_S1), "string type"), H5Tclose);
  check_status(H5Tset_size(type, variable ? H5T_VARIABLE : (value.empty() ? 1 : value.size())),
               "string type");
  if (!variable) H5Tset_strpad(type, H5T_STR_NULLPAD);
  H5Tset_cset(type, H5T_CSET_UTF8);
  Handle space(check(H5Screate(H5S_SCALAR), "scalar space"), H5Sclose);
  Handle attr(check(H5Acreate2(object, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT),
                    "cannot create attribute " + name),
              H5Aclose);
  const std::string padded = value.empty() ? std::string(1, '\0') : value;
  const char* text = padded.c_str();  // a variable-length string is written through a pointer to it
  check_status(H5Awrite(attr, type, variable ? static_cast<const void*>(&text) : padded.data()),
               "cannot write attribute " + name);
}

bool has_attribute(hid_t object, const std::string& name) {
  return H5Aexists(object, name.c_str()) > 0;
}

std::string read_string_attribute(hid_t object, const std::string& name) {
  Handle attr = open_attribute(object, name);
  Handle type(check(H5Aget_type(attr), "type of " + name), H5Tclose);
  if (H5Tget_class(type) != H5T_STRING) fail("attribute " + name + " is not a string");
  if (H5Tis_variable_str(type) > 0) {
    Handle mem(check(H5Tcopy(H5T_C_S1), "string type"), H5Tclose);
    H5Tset_size(mem, H5T_VARIABLE);
    H5Tset_cset(mem, H5Tget_cset(type));
    char* text = nullptr;
    check_status(H5Aread(attr, mem, &text), "cannot read attribute " + name);
    std::string out = text ? text : "";
    H5free_memory(text);
    return out;
  }
  std::string out(H5Tget_size(type), '\0');
  check_status(H5Aread(attr, type, out.data()), "cannot read attribute " + name);
  while (!out.empty() && out.back() == '\0') out.pop_back();
  return out;
}

std::string read_string_attribute(hid_t object, const std::string& dataset, const std::string& name) {
  Handle set(check(H5Oopen(object, dataset.c_str(), H5P_DEFAULT), "cannot open " + dataset), H5Oclose);
  return read_string_attribute(set, name);
}

double read_double_attribute(hid_t object, const std::string& name) {
  const auto v = read_double_attributes(object, name);
  if (v.size() != 1) fail("attribute " + name + " is not a scalar");
  return v[0];
}

long long read_int_attribute(hid_t object, const std::string& name) {
  const auto v = read_int_attributes(object, name);
  if (v.size() != 1) fail("attribute " + name + " is not a scalar");
  return v[0];
}

std::vector<double> read_double_attributes(hid_t object, const std::string& name) {
  return read_array_attribute<double>(object, name, H5T_NATIVE_DOUBLE, H5T_FLOAT, "numeric");
}

std::vector<long long> read_int_attributes(hid_t object, const std::string& name) {
  return read_array_attribute<long long>(object, name, H5T_NATIVE_LLONG, H5T_INTEGER, "an integer");
}

std::vector<AttributeInfo> list_attributes(hid_t object) {
  // H5Aiterate2 exists unchanged in HDF5 1.10 (Debian 12) and later, unlike H5Oget_info*.
  std::vector<std::string> names;
  hsize_t index = 0;
  auto collect = [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
    static_cast<std::vector<std::string>*>(data)->emplace_back(name);
    return 0;
  };
  check_status(H5Aiterate2(object, H5_INDEX_NAME, H5_ITER_INC, &index, collect, &names),
               "cannot list attributes");
  std::vector<AttributeInfo> out;
  for (const std::string& name : names) {
    Handle attr = open_attribute(object, name);
    Handle type(check(H5Aget_type(attr), "type of " + name), H5Tclose);
    Handle space(check(H5Aget_space(attr), "space " + name), H5Sclose);
    out.push_back({name, H5Tget_class(type), H5Sget_simple_extent_npoints(space)});
  }
  return out;
}

std::vector<std::string> list_links(hid_t group) {
  std::vector<std::string> names;
  H5G_info_t info;
  check_status(H5Gget_info(group, &info), "cannot list a group");
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t len =
        H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) fail("cannot list a group");
    std::string name(static_cast<std::size_t>(len), '\0');
    H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size() + 1, H5P_DEFAULT);
    names.push_back(name);
  }
  return names;
}

}  // namespace rheobed::base::h5
