// The DEM's box and its neighbour search (dem.hpp): periodic in x and z, walls at y = 0 and y = height;
// linked cells, and a Verlet list of the pairs within a cut-off plus a skin (rebuilt by the DEM when a
// sphere has moved half the skin since the list was built).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "rheobed/dns/contact.hpp"
#include "rheobed/dns/particle_set.hpp"

namespace rheobed::dns {

struct PeriodicBox {
  double length_x = 1, height = 1, length_z = 1;  // [m]
  // The shortest periodic image of a difference of two wrapped positions (one period at most: std::round
  // was a libm call in the hottest loop).
  Vec3 minimum_image(Vec3 d) const {
    if (d.x > 0.5 * length_x)
      d.x -= length_x;
    else if (d.x < -0.5 * length_x)
      d.x += length_x;
    if (d.z > 0.5 * length_z)
      d.z -= length_z;
    else if (d.z < -0.5 * length_z)
      d.z += length_z;
    return d;
  }
  // x and z into [0, L).
  void wrap(Vec3& x) const {
    x.x -= length_x * std::floor(x.x / length_x);
    x.z -= length_z * std::floor(x.z / length_z);
    if (x.x >= length_x) x.x = 0;  // -tiny + L rounds to L
    if (x.z >= length_z) x.z = 0;
  }
};

// Linked cells of at least `size` over the box (periodic x and z, walls in y): visit(a, b) for every
// a < `first` and every b in the 27 cells around a's (b = a included), in a fixed order. With fewer than
// 3 cells along an axis (where the periodic stencil would visit a cell twice): every b < x.size().
template <typename F>
void visit_neighbours(const std::vector<Vec3>& x, std::size_t first, const PeriodicBox& box, double size,
                      F&& visit) {
  const double lx = box.length_x, ly = box.height, lz = box.length_z;
  const std::size_t n = x.size();
  const int nx = std::max(1, static_cast<int>(lx / size)), ny = std::max(1, static_cast<int>(ly / size)),
            nz = std::max(1, static_cast<int>(lz / size));
  if (nx < 3 || ny < 3 || nz < 3) {
    for (std::size_t a = 0; a < first; ++a)
      for (std::size_t b = 0; b < n; ++b) visit(a, b);
    return;
  }
  std::vector<std::vector<std::uint32_t>> cells(static_cast<std::size_t>(nx) * ny * nz);
  auto cell_of = [&](Vec3 p, int& i, int& j, int& k) {
    const double fx = p.x / lx - std::floor(p.x / lx), fz = p.z / lz - std::floor(p.z / lz);
    i = std::min(nx - 1, static_cast<int>(fx * nx));
    j = std::clamp(static_cast<int>(p.y / ly * ny), 0, ny - 1);
    k = std::min(nz - 1, static_cast<int>(fz * nz));
  };
  for (std::size_t a = 0; a < n; ++a) {
    int i, j, k;
    cell_of(x[a], i, j, k);
    cells[(static_cast<std::size_t>(k) * ny + j) * nx + i].push_back(static_cast<std::uint32_t>(a));
  }
  for (std::size_t a = 0; a < first; ++a) {
    int i, j, k;
    cell_of(x[a], i, j, k);
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -1; dj <= 1; ++dj) {
        const int jj = j + dj;
        if (jj < 0 || jj >= ny) continue;
        for (int di = -1; di <= 1; ++di) {
          const int ii = (i + di + nx) % nx, kk = (k + dk + nz) % nz;
          for (std::uint32_t b : cells[(static_cast<std::size_t>(kk) * ny + jj) * nx + ii]) visit(a, b);
        }
      }
  }
}

// The Verlet list: each listed pair has at least one of the first `owned` spheres (the rest are ghosts).
class NeighbourList {
 public:
  using Pair = std::pair<std::uint32_t, std::uint32_t>;
  // Lists every pair `close(a, b)` accepts among the candidates of linked cells of `cell` size, once: two
  // owned spheres from the lower index, an owned sphere and a ghost from the owned one; stored with the
  // lower id first (the orientation both ranks of a shared pair compute it in). Records the owned spheres'
  // positions (the drift since the build decides the next one).
  template <class Close>
  void build(const ParticleSet& p, std::size_t owned, const PeriodicBox& box, double cell, Close&& close) {
    pairs_.clear();
    visit_neighbours(p.x, owned, box, cell, [&](std::size_t a, std::size_t b) {  // O(N)
      if (b < owned ? b <= a : false) return;
      if (!close(a, b)) return;
      if (p.id[b] < p.id[a]) std::swap(a, b);
      pairs_.emplace_back(static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b));
    });
    x_at_build_.assign(p.x.begin(), p.x.begin() + static_cast<std::ptrdiff_t>(owned));
  }
  const std::vector<Pair>& pairs() const { return pairs_; }
  std::size_t size() const { return pairs_.size(); }
  const Pair& operator[](std::size_t q) const { return pairs_[q]; }
  const std::vector<Vec3>& x_at_build() const { return x_at_build_; }  // the owned spheres'

 private:
  std::vector<Pair> pairs_;
  std::vector<Vec3> x_at_build_;
};

}  // namespace rheobed::dns
