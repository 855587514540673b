// Minimal HDF5 C-API helpers for the DNS outputs (written on rank 0 after a gather). Private to dns: the
// engine depends on no other rheobed module (DESIGN.md §2), so it does not share rheology's helpers.
#pragma once

#include <hdf5.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace rheobed::dns::h5 {

class Id {
 public:
  Id(hid_t id, herr_t (*close)(hid_t), const std::string& what) : id_(id), close_(close) {
    if (id < 0) throw std::runtime_error("HDF5: " + what);
  }
  ~Id() {
    if (id_ >= 0) close_(id_);
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  operator hid_t() const { return id_; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

inline void check(herr_t s, const std::string& what) {
  if (s < 0) throw std::runtime_error("HDF5: " + what);
}

inline void write_dataset(hid_t loc, const std::string& name, const std::vector<hsize_t>& dims,
                          const double* data) {
  Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose, "space " + name);
  Id set(H5Dcreate2(loc, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
         H5Dclose, "create " + name);
  check(H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + name);
}

inline std::vector<double> read_dataset(hid_t loc, const std::string& name,
                                        std::vector<hsize_t>* dims = nullptr) {
  Id set(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose, "missing dataset " + name);
  Id space(H5Dget_space(set), H5Sclose, "space " + name);
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> d(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space, d.data(), nullptr);
  hsize_t n = 1;
  for (hsize_t x : d) n *= x;
  std::vector<double> v(n);
  if (n) check(H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "read " + name);
  if (dims) *dims = d;
  return v;
}

template <typename T>
void write_attribute(hid_t obj, const std::string& name, const std::vector<T>& v) {
  const hsize_t n = v.size();
  Id space(H5Screate_simple(1, &n, nullptr), H5Sclose, "space " + name);
  const hid_t file_type = std::is_same_v<T, double> ? H5T_IEEE_F64LE : H5T_STD_I64LE;
  const hid_t mem_type = std::is_same_v<T, double> ? H5T_NATIVE_DOUBLE : H5T_NATIVE_LLONG;
  Id a(H5Acreate2(obj, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
       "attribute " + name);
  check(H5Awrite(a, mem_type, v.data()), "attribute " + name);
}

inline void write_attribute(hid_t obj, const std::string& name, double v) {
  write_attribute(obj, name, std::vector<double>{v});
}
inline void write_attribute(hid_t obj, const std::string& name, long long v) {
  write_attribute(obj, name, std::vector<long long>{v});
}

inline void write_attribute(hid_t obj, const std::string& name, const std::string& v) {
  Id type(H5Tcopy(H5T_C_S1), H5Tclose, "string type");
  H5Tset_size(type, v.empty() ? 1 : v.size());
  H5Tset_cset(type, H5T_CSET_UTF8);
  Id space(H5Screate(H5S_SCALAR), H5Sclose, "scalar space");
  Id a(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose, "attribute " + name);
  const std::string padded = v.empty() ? std::string(1, '\0') : v;
  check(H5Awrite(a, type, padded.data()), "attribute " + name);
}

template <typename T>
std::vector<T> read_attribute(hid_t obj, const std::string& name) {
  Id a(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "missing attribute " + name);
  Id space(H5Aget_space(a), H5Sclose, "space " + name);
  std::vector<T> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
  check(H5Aread(a, std::is_same_v<T, double> ? H5T_NATIVE_DOUBLE : H5T_NATIVE_LLONG, v.data()),
        "read " + name);
  return v;
}

inline std::string read_string_attribute(hid_t obj, const std::string& name) {
  Id a(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "missing attribute " + name);
  Id type(H5Aget_type(a), H5Tclose, "type " + name);
  std::string s(H5Tget_size(type), '\0');
  check(H5Aread(a, type, s.data()), "read " + name);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

}  // namespace rheobed::dns::h5
