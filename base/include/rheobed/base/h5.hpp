// The one HDF5 wrapper of rheobed: RAII handles and typed reads and writes over the HDF5 C API (Debian's
// HDF5 C++ bindings are not built for the parallel library the DNS needs, so the C API is used
// everywhere). Every function throws h5::Error naming the object on failure; readers of user files catch
// it and rethrow an InputError naming the file (error.hpp). QuietErrors keeps HDF5's own diagnostics
// ("HDF5-DIAG ...") off the terminal: programs hold one for their whole run (program.hpp).
#pragma once

#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace rheobed::base::h5 {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Owns one HDF5 identifier and closes it with the matching H5*close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), close_(closer) {}
  ~Handle() { close(); }
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      close();
      id_ = o.id_;
      close_ = o.close_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  operator hid_t() const { return id_; }
  bool valid() const { return id_ >= 0; }
  // Closes now; the status of H5*close (a file's close flushes: < 0 on a full disk).
  herr_t close() {
    herr_t s = 0;
    if (id_ >= 0 && close_) s = close_(id_);
    id_ = H5I_INVALID_HID;
    return s;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer close_ = nullptr;
};

// Silences HDF5's automatic error-stack printing for its lifetime (errors are reported by exceptions).
class QuietErrors {
 public:
  QuietErrors() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

// Files and groups (files are created by base/atomic_file.hpp's writers). open_* throw Error.
Handle open_file_readonly(const std::filesystem::path& path);
Handle open_file_readwrite(const std::filesystem::path& path);
bool is_hdf5(const std::filesystem::path& path);  // an existing regular file with the HDF5 signature
Handle create_group(hid_t parent, const std::string& name);
Handle open_group(hid_t parent, const std::string& name);  // throws Error if absent
bool exists(hid_t parent, const std::string& path);        // a link (dataset, group), nested paths too

// Datasets. Element types: double (float64), std::int64_t (int64), unsigned char (uint8). `dims` is the
// shape (x fastest is the caller's convention: dims = {N_z, N_y, N_x}); `unit` becomes a string attribute
// when not empty.
template <typename T>
void write_dataset(hid_t parent, const std::string& name, const std::vector<hsize_t>& dims, const T* data,
                   const std::string& unit = "");
inline void write_vector(hid_t parent, const std::string& name, const std::vector<double>& v,
                         const std::string& unit = "") {
  write_dataset(parent, name, {static_cast<hsize_t>(v.size())}, v.data(), unit);
}
// Reads a numeric dataset converted to T; its shape in *dims. Error if absent or not numeric.
template <typename T>
std::vector<T> read_dataset(hid_t parent, const std::string& name, std::vector<hsize_t>* dims = nullptr);
// A 1-D numeric dataset as float64.
std::vector<double> read_vector(hid_t parent, const std::string& name);

// Attributes: scalars (double, int64, string) and 1-D arrays (double, int64). Strings up to
// kLongStringAttribute bytes are fixed-length, longer ones variable-length (the object header that holds
// fixed-length attributes is capped at 64 KB).
inline constexpr std::size_t kLongStringAttribute = 8192;
void write_attribute(hid_t object, const std::string& name, double value);
void write_attribute(hid_t object, const std::string& name, long long value);
void write_attribute(hid_t object, const std::string& name, const std::string& value);
void write_attribute(hid_t object, const std::string& name, const char* value);
void write_attribute(hid_t object, const std::string& name, const std::vector<double>& values);
void write_attribute(hid_t object, const std::string& name, const std::vector<long long>& values);
bool has_attribute(hid_t object, const std::string& name);
std::string read_string_attribute(hid_t object, const std::string& name);
double read_double_attribute(hid_t object, const std::string& name);
long long read_int_attribute(hid_t object, const std::string& name);  // must be an integer attribute
std::vector<double> read_double_attributes(hid_t object, const std::string& name);
std::vector<long long> read_int_attributes(hid_t object, const std::string& name);
std::string read_string_attribute(hid_t object, const std::string& dataset, const std::string& name);

// Names and classes of the attributes of an object, in name order.
struct AttributeInfo {
  std::string name;
  H5T_class_t type_class;
  hssize_t elements;
};
std::vector<AttributeInfo> list_attributes(hid_t object);
// Names of the links (datasets, groups) in a group, in name order.
std::vector<std::string> list_links(hid_t group);

}  // namespace rheobed::base::h5
