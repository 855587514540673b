// Random dense sphere packings by FIRE minimisation of the harmonic overlap energy (packing.hpp).
#include "rheobed/reconstruct/packing.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

namespace rheobed::reconstruct {
namespace {

// Cell list over a periodic box in units of the diameter; positions are kept in [0, L) per axis.
class CellList {
 public:
  CellList(const std::array<double, 3>& box, double cutoff) : box_(box) {
    for (int a = 0; a < 3; ++a) {
      n_[a] = std::max(1, static_cast<int>(std::floor(box[a] / cutoff)));
      // The neighbour cells -1, 0, +1 modulo n, each once (n < 3 would repeat them).
      for (int o = -1; o <= 1; ++o) {
        const int c = ((o % n_[a]) + n_[a]) % n_[a];
        if (std::find(offsets_[a].begin(), offsets_[a].end(), c) == offsets_[a].end())
          offsets_[a].push_back(c);
      }
    }
    start_.assign(static_cast<std::size_t>(n_[0] * n_[1] * n_[2]) + 1, 0);
  }

  void build(const std::vector<double>& x) {
    const std::size_t count = x.size() / 3;
    cell_.resize(count);
    std::fill(start_.begin(), start_.end(), 0);
    for (std::size_t i = 0; i < count; ++i) {
      int c[3];
      for (int a = 0; a < 3; ++a)
        c[a] = std::min(n_[a] - 1, static_cast<int>(x[3 * i + a] / box_[a] * n_[a]));
      cell_[i] = (c[2] * n_[1] + c[1]) * n_[0] + c[0];
      ++start_[static_cast<std::size_t>(cell_[i]) + 1];
    }
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    order_.resize(count);
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < count; ++i)
      order_[static_cast<std::size_t>(fill[cell_[i]]++)] = static_cast<int>(i);
  }

  // Calls f(i, j) once for every unordered pair i < j in the same or neighbouring cells.
  template <typename F>
  void for_each_candidate(F&& f) const {
    for (int cz = 0; cz < n_[2]; ++cz)
      for (int cy = 0; cy < n_[1]; ++cy)
        for (int cx = 0; cx < n_[0]; ++cx) {
          const int home = (cz * n_[1] + cy) * n_[0] + cx;
          for (int oz : offsets_[2])
            for (int oy : offsets_[1])
              for (int ox : offsets_[0]) {
                const int other =
                    (((cz + oz) % n_[2]) * n_[1] + (cy + oy) % n_[1]) * n_[0] + (cx + ox) % n_[0];
                for (int p = start_[home]; p < start_[home + 1]; ++p)
                  for (int q = start_[other]; q < start_[other + 1]; ++q) {
                    const int i = order_[p], j = order_[q];
                    if (i < j) f(i, j);
                  }
              }
        }
  }

 private:
  std::array<double, 3> box_;
  std::array<int, 3> n_{};
  std::array<std::vector<int>, 3> offsets_;
  std::vector<int> start_, order_, cell_;
};

// Minimum-image difference of two coordinates in [0, L).
inline double min_image(double d, double L) {
  if (d > 0.5 * L) return d - L;
  if (d < -0.5 * L) return d + L;
  return d;
}

inline double wrap(double v, double L) {
  v -= L * std::floor(v / L);
  return v >= L ? v - L : (v < 0 ? 0.0 : v);
}

// Uniform in [0, 1) from the top 53 bits: the same numbers on every standard library.
inline double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

}  // namespace

Packing pack_spheres(const PackingOptions& o) {
  if (!(o.diameter > 0) || !std::isfinite(o.diameter))
    throw std::invalid_argument("pack_spheres: expected a diameter > 0");
  if (!(o.phi > 0 && o.phi < 0.74))
    throw std::invalid_argument("pack_spheres: expected 0 < phi < 0.74, got " + std::to_string(o.phi));
  if (o.adjust_axis < 0 || o.adjust_axis > 2)
    throw std::invalid_argument("pack_spheres: adjust_axis must be 0, 1 or 2");
  if (!(o.max_overlap > 0)) throw std::invalid_argument("pack_spheres: expected max_overlap > 0");
  if (o.max_iterations < 1) throw std::invalid_argument("pack_spheres: expected max_iterations >= 1");
  const double d = o.diameter;
  const double v_sphere = std::numbers::pi / 6 * d * d * d;
  for (double L : o.length)
    if (!(L > 0) || !std::isfinite(L)) throw std::invalid_argument("pack_spheres: expected box lengths > 0");
  const double volume = o.length[0] * o.length[1] * o.length[2];
  const double n_real = std::round(o.phi * volume / v_sphere);
  if (n_real < 2) throw std::invalid_argument("pack_spheres: the box holds fewer than 2 spheres");
  if (n_real > 1e7) throw std::invalid_argument("pack_spheres: more than 1e7 spheres requested");
  const auto n = static_cast<std::size_t>(n_real);

  Packing out;
  out.lo = o.lo;
  out.length = o.length;
  out.diameter = d;
  {
    double others = 1;
    for (int a = 0; a < 3; ++a)
      if (a != o.adjust_axis) others *= o.length[a];
    out.length[o.adjust_axis] = n_real * v_sphere / (o.phi * others);
  }
  for (double L : out.length)
    if (L < 2 * d)
      throw std::invalid_argument("pack_spheres: every box length must be >= 2 d (minimum image)");
  out.phi = n_real * v_sphere / (out.length[0] * out.length[1] * out.length[2]);

  // Work in units of d.
  const std::array<double, 3> box = {out.length[0] / d, out.length[1] / d, out.length[2] / d};
  std::mt19937_64 rng(o.seed);
  std::vector<double> x(3 * n), v(3 * n, 0.0), f(3 * n, 0.0), x_ref;
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) x[3 * i + a] = wrap(uniform01(rng) * box[a], box[a]);

  // Verlet pairs within 1 + skin, rebuilt when a sphere has moved more than skin / 2.
  const double skin = 0.3;
  CellList cells(box, 1 + skin);
  std::vector<std::pair<int, int>> pairs;
  auto rebuild = [&] {
    cells.build(x);
    pairs.clear();
    const double rc2 = (1 + skin) * (1 + skin);
    cells.for_each_candidate([&](int i, int j) {
      double r2 = 0;
      for (int a = 0; a < 3; ++a) {
        const double dx = min_image(x[3 * j + a] - x[3 * i + a], box[a]);
        r2 += dx * dx;
      }
      if (r2 < rc2) pairs.emplace_back(i, j);
    });
    x_ref = x;
  };
  auto moved_too_far = [&] {
    const double limit2 = 0.25 * skin * skin;
    for (std::size_t i = 0; i < n; ++i) {
      double r2 = 0;
      for (int a = 0; a < 3; ++a) {
        const double dx = min_image(x[3 * i + a] - x_ref[3 * i + a], box[a]);
        r2 += dx * dx;
      }
      if (r2 > limit2) return true;
    }
    return false;
  };
  // Forces -dE/dx; returns the largest overlap.
  auto forces = [&] {
    std::fill(f.begin(), f.end(), 0.0);
    double worst = 0;
    for (const auto& [i, j] : pairs) {
      double dx[3], r2 = 0;
      for (int a = 0; a < 3; ++a) {
        dx[a] = min_image(x[3 * j + a] - x[3 * i + a], box[a]);
        r2 += dx[a] * dx[a];
      }
      if (r2 >= 1) continue;
      const double r = std::sqrt(r2);
      const double overlap = 1 - r;
      worst = std::max(worst, overlap);
      if (r < 1e-12) {  // coincident centres: push apart along x
        f[3 * i] -= overlap;
        f[3 * j] += overlap;
        continue;
      }
      const double s = overlap / r;
      for (int a = 0; a < 3; ++a) {
        f[3 * i + a] -= s * dx[a];
        f[3 * j + a] += s * dx[a];
      }
    }
    return worst;
  };

  // FIRE 2.0 (Guenole et al. 2020, Algorithm 2) in reduced units (d = 1, unit mass and stiffness).
  const double dt_max = 0.5, dt_min = 0.002, f_inc = 1.1, f_dec = 0.5, alpha0 = 0.1, f_alpha = 0.99;
  const int n_delay = 5;
  double dt = 0.1, alpha = alpha0;
  int n_positive = 0;
  rebuild();
  for (int it = 0;; ++it) {
    if (moved_too_far()) rebuild();
    const double worst = forces();
    if (worst < o.max_overlap) {
      out.max_overlap = worst;
      out.iterations = it;
      break;
    }
    if (it >= o.max_iterations)
      throw std::runtime_error("pack_spheres: no overlap-free packing at phi = " + std::to_string(o.phi) +
                               " after " + std::to_string(o.max_iterations) +
                               " FIRE iterations (largest overlap " + std::to_string(worst) +
                               " d); random close packing is ~0.64");
    double power = 0, vv = 0, ff = 0;
    for (std::size_t k = 0; k < 3 * n; ++k) power += f[k] * v[k];
    if (power > 0) {
      if (++n_positive > n_delay) {
        dt = std::min(dt * f_inc, dt_max);
        alpha *= f_alpha;
      }
    } else {
      n_positive = 0;
      dt = std::max(dt * f_dec, dt_min);
      alpha = alpha0;
      for (std::size_t k = 0; k < 3 * n; ++k) x[k] -= 0.5 * dt * v[k];
      std::fill(v.begin(), v.end(), 0.0);
    }
    for (std::size_t k = 0; k < 3 * n; ++k) {
      v[k] += dt * f[k];
      vv += v[k] * v[k];
      ff += f[k] * f[k];
    }
    const double mix = ff > 0 ? alpha * std::sqrt(vv / ff) : 0.0;
    for (std::size_t k = 0; k < 3 * n; ++k) {
      v[k] = (1 - alpha) * v[k] + mix * f[k];
      x[k] += dt * v[k];
    }
    for (std::size_t i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a) x[3 * i + a] = wrap(x[3 * i + a], box[a]);
  }

  out.centres.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) out.centres[i][a] = out.lo[a] + d * x[3 * i + a];
  return out;
}

double max_overlap(const Packing& p) {
  if (!(p.diameter > 0) || p.centres.empty()) return 0;
  const double d = p.diameter;
  const std::array<double, 3> box = {p.length[0] / d, p.length[1] / d, p.length[2] / d};
  std::vector<double> x(3 * p.centres.size());
  for (std::size_t i = 0; i < p.centres.size(); ++i)
    for (int a = 0; a < 3; ++a) x[3 * i + a] = wrap((p.centres[i][a] - p.lo[a]) / d, box[a]);
  CellList cells(box, 1.0);
  cells.build(x);
  double worst = 0;
  cells.for_each_candidate([&](int i, int j) {
    double r2 = 0;
    for (int a = 0; a < 3; ++a) {
      const double dx = min_image(x[3 * j + a] - x[3 * i + a], box[a]);
      r2 += dx * dx;
    }
    if (r2 < 1) worst = std::max(worst, 1 - std::sqrt(r2));
  });
  return worst;
}

}  // namespace rheobed::reconstruct
