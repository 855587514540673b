#include "hdf5_file.hpp"

#include <stdexcept>

namespace rheobed::rheology::h5 {
namespace {

[[noreturn]] void fail(const std::string& what) {
  throw std::runtime_error(what);
}

hid_t check(hid_t id, const std::string& what) {
  if (id < 0) fail(what);
  return id;
}

void check(herr_t status, const char* op, const std::string& name) {
  if (status < 0) fail(std::string("HDF5 ") + op + " failed for '" + name + "'");
}

}  // namespace

Handle create_file(const std::string& path) {
  return {check(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                "cannot create HDF5 file " + path),
          H5Fclose};
}

Handle open_file_readonly(const std::string& path) {
  return {check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "not a readable HDF5 file"), H5Fclose};
}

Handle create_group(hid_t parent, const std::string& name) {
  return {check(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                "cannot create group " + name),
          H5Gclose};
}

Handle open_group(hid_t parent, const std::string& name) {
  if (H5Lexists(parent, name.c_str(), H5P_DEFAULT) <= 0) return {};
  return {check(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), "cannot open group " + name), H5Gclose};
}

void write_vector(hid_t parent, const std::string& name, const std::vector<double>& values) {
  const hsize_t dims[1] = {values.size()};
  Handle space(check(H5Screate_simple(1, dims, nullptr), "dataspace " + name), H5Sclose);
  Handle set(check(H5Dcreate2(parent, name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT,
                              H5P_DEFAULT),
                   "cannot create dataset " + name),
             H5Dclose);
  if (!values.empty())
    check(H5Dwrite(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), "write",
          name);
}

std::vector<double> read_vector(hid_t parent, const std::string& name) {
  Handle set(check(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), "cannot open dataset"), H5Dclose);
  Handle space(check(H5Dget_space(set.get()), "dataspace"), H5Sclose);
  if (H5Sget_simple_extent_ndims(space.get()) != 1) fail("a 1-D dataset");
  Handle type(check(H5Dget_type(set.get()), "type"), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) fail("a numeric dataset");
  hsize_t n = 0;
  H5Sget_simple_extent_dims(space.get(), &n, nullptr);
  std::vector<double> v(n);
  if (n > 0)
    check(H5Dread(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "read", name);
  return v;
}

void write_string_attribute(hid_t object, const std::string& name, const std::string& value) {
  Handle type(check(H5Tcopy(H5T_C_S1), "string type"), H5Tclose);
  H5Tset_size(type.get(), value.empty() ? 1 : value.size());
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  Handle space(check(H5Screate(H5S_SCALAR), "scalar space"), H5Sclose);
  Handle attr(check(H5Acreate2(object, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                    "cannot create attribute " + name),
              H5Aclose);
  const std::string padded = value.empty() ? std::string(1, '\0') : value;
  check(H5Awrite(attr.get(), type.get(), padded.data()), "attribute write", name);
}

namespace {
template <typename T>
void write_numeric_attribute(hid_t object, const std::string& name, hid_t file_type, hid_t mem_type,
                             T value) {
  Handle space(check(H5Screate(H5S_SCALAR), "scalar space"), H5Sclose);
  Handle attr(check(H5Acreate2(object, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                    "cannot create attribute " + name),
              H5Aclose);
  check(H5Awrite(attr.get(), mem_type, &value), "attribute write", name);
}

Handle open_attribute(hid_t object, const std::string& name) {
  return {check(H5Aopen(object, name.c_str(), H5P_DEFAULT), "missing attribute"), H5Aclose};
}
}  // namespace

void write_double_attribute(hid_t object, const std::string& name, double value) {
  write_numeric_attribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, value);
}

void write_int_attribute(hid_t object, const std::string& name, long long value) {
  write_numeric_attribute(object, name, H5T_STD_I64LE, H5T_NATIVE_LLONG, value);
}

bool has_attribute(hid_t object, const std::string& name) {
  return H5Aexists(object, name.c_str()) > 0;
}

std::string read_string_attribute(hid_t object, const std::string& name) {
  Handle attr = open_attribute(object, name);
  Handle type(check(H5Aget_type(attr.get()), "type"), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING) fail("a string attribute");
  if (H5Tis_variable_str(type.get()) > 0) {
    Handle mem(check(H5Tcopy(H5T_C_S1), "string type"), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    H5Tset_cset(mem.get(), H5Tget_cset(type.get()));
    char* text = nullptr;
    check(H5Aread(attr.get(), mem.get(), &text), "attribute read", name);
    std::string out = text ? text : "";
    H5free_memory(text);
    return out;
  }
  const std::size_t size = H5Tget_size(type.get());
  std::string out(size, '\0');
  check(H5Aread(attr.get(), type.get(), out.data()), "attribute read", name);
  while (!out.empty() && out.back() == '\0') out.pop_back();
  return out;
}

double read_double_attribute(hid_t object, const std::string& name) {
  Handle attr = open_attribute(object, name);
  double v = 0.0;
  check(H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &v), "attribute read", name);
  return v;
}

long long read_int_attribute(hid_t object, const std::string& name) {
  Handle attr = open_attribute(object, name);
  Handle type(check(H5Aget_type(attr.get()), "type"), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_INTEGER) fail("an integer attribute");
  long long v = 0;
  check(H5Aread(attr.get(), H5T_NATIVE_LLONG, &v), "attribute read", name);
  return v;
}

std::vector<AttributeInfo> list_attributes(hid_t object) {
  // H5Aiterate2 exists unchanged in HDF5 1.10 (Debian 12) and later, unlike H5Oget_info*.
  std::vector<std::string> names;
  hsize_t index = 0;
  auto collect = [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
    static_cast<std::vector<std::string>*>(data)->emplace_back(name);
    return 0;
  };
  check(H5Aiterate2(object, H5_INDEX_NAME, H5_ITER_INC, &index, collect, &names), "attribute iteration",
        "attributes");
  std::vector<AttributeInfo> out;
  for (const std::string& name : names) {
    Handle attr = open_attribute(object, name);
    Handle type(check(H5Aget_type(attr.get()), "type"), H5Tclose);
    Handle space(check(H5Aget_space(attr.get()), "space"), H5Sclose);
    out.push_back({name, H5Tget_class(type.get()), H5Sget_simple_extent_npoints(space.get())});
  }
  return out;
}

std::vector<std::string> list_links(hid_t group) {
  std::vector<std::string> names;
  H5G_info_t info;
  check(H5Gget_info(group, &info), "group info", "links");
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t len =
        H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    std::string name(static_cast<std::size_t>(len), '\0');
    H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size() + 1, H5P_DEFAULT);
    names.push_back(name);
  }
  return names;
}

}  // namespace rheobed::rheology::h5
