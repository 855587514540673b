// Minimal RAII over the HDF5 C API (Debian's HDF5 C++ bindings are unavailable in the parallel builds the
// DNS will need, so rheobed uses the C API everywhere). Private to the rheology library.
#pragma once

#include <hdf5.h>

#include <string>
#include <vector>

namespace rheobed::rheology::h5 {

// Owns one HDF5 identifier and closes it with the matching H5*close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer close) : id_(id), close_(close) {}
  ~Handle() { reset(); }
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      close_ = o.close_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = H5I_INVALID_HID;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer close_ = nullptr;
};

// Silences HDF5's automatic error stack printing for its lifetime (errors are reported by exceptions).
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

// Each throws std::runtime_error with `what` on failure.
Handle create_file(const std::string& path);
Handle open_file_readonly(const std::string& path);
Handle create_group(hid_t parent, const std::string& name);
Handle open_group(hid_t parent, const std::string& name);  // invalid handle if absent

void write_vector(hid_t parent, const std::string& name, const std::vector<double>& values);
std::vector<double> read_vector(hid_t parent, const std::string& name);  // 1-D float64 (converts)

void write_string_attribute(hid_t object, const std::string& name, const std::string& value);
void write_double_attribute(hid_t object, const std::string& name, double value);
void write_int_attribute(hid_t object, const std::string& name, long long value);
bool has_attribute(hid_t object, const std::string& name);
std::string read_string_attribute(hid_t object, const std::string& name);
double read_double_attribute(hid_t object, const std::string& name);
long long read_int_attribute(hid_t object, const std::string& name);

// Names and classes of the attributes of an object, in creation-independent (name) order.
struct AttributeInfo {
  std::string name;
  H5T_class_t type_class;
  hssize_t elements;
};
std::vector<AttributeInfo> list_attributes(hid_t object);
// Names of the links (datasets, groups) in a group.
std::vector<std::string> list_links(hid_t group);

}  // namespace rheobed::rheology::h5
