// A scalar field on this rank's slab with one ghost layer on every side, x fastest in memory.
// Interior indices: i in [0, nx), j in [0, ny), k in [0, nz_local); ghosts at -1 and n.
#pragma once

#include <cstddef>
#include <vector>

namespace rheobed::dns {

class Field {
 public:
  Field() = default;
  Field(int nx, int ny, int nz)
      : nx_(nx),
        ny_(ny),
        nz_(nz),
        sy_(nx + 2),
        sz_((nx + 2) * (ny + 2)),
        data_(static_cast<std::size_t>((nx + 2) * (ny + 2) * (nz + 2)), 0.0) {}

  double& operator()(int i, int j, int k) { return data_[index(i, j, k)]; }
  double operator()(int i, int j, int k) const { return data_[index(i, j, k)]; }
  std::size_t index(int i, int j, int k) const {
    return static_cast<std::size_t>((i + 1) + (j + 1) * sy_ + (k + 1) * sz_);
  }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  int nz() const { return nz_; }
  std::ptrdiff_t stride_y() const { return sy_; }
  std::ptrdiff_t stride_z() const { return sz_; }
  double* data() { return data_.data(); }
  const double* data() const { return data_.data(); }
  std::vector<double>& storage() { return data_; }
  const std::vector<double>& storage() const { return data_; }
  void fill(double v) { std::fill(data_.begin(), data_.end(), v); }

 private:
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::ptrdiff_t sy_ = 0, sz_ = 0;
  std::vector<double> data_;
};

}  // namespace rheobed::dns
