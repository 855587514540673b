#include "rheobed/dns/spectral_solver.hpp"
#include "rheobed/base/constants.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <stdexcept>

namespace rheobed::dns {
namespace {

using rheobed::base::kPi;

struct AxisTransform {
  fftw_r2r_kind forward, backward;
  int first, n;  // first unknown index, number of unknowns (global)
  double norm;   // forward+backward scaling
  std::vector<double> eig;
};

AxisTransform axis_transform(const Domain& d, int axis, Variable var) {
  const int N = d.cells[axis];
  const double l2 = d.spacing * d.spacing;
  AxisTransform t{};
  if (!d.wall(axis)) {
    t = {FFTW_R2HC, FFTW_HC2R, 0, N, static_cast<double>(N), {}};
    for (int m = 0; m < N; ++m) t.eig.push_back(-4.0 / l2 * std::pow(std::sin(kPi * m / N), 2));
  } else if (var == kPressure) {
    t = {FFTW_REDFT10, FFTW_REDFT01, 0, N, 2.0 * N, {}};
    for (int m = 0; m < N; ++m) t.eig.push_back(-4.0 / l2 * std::pow(std::sin(kPi * m / (2.0 * N)), 2));
  } else if (var != axis) {
    t = {FFTW_RODFT10, FFTW_RODFT01, 0, N, 2.0 * N, {}};
    for (int m = 1; m <= N; ++m) t.eig.push_back(-4.0 / l2 * std::pow(std::sin(kPi * m / (2.0 * N)), 2));
  } else {
    t = {FFTW_RODFT00, FFTW_RODFT00, 1, N - 1, 2.0 * N, {}};
    // DST-I on the N - 1 interior faces (x_0 = x_N = 0): the basis sin(pi m j/N) gives
    // -(4/l^2) sin^2(pi m/2N). DESIGN.md's table prints sin^2(pi m/N) here, which is the periodic value.
    for (int m = 1; m <= N - 1; ++m) t.eig.push_back(-4.0 / l2 * std::pow(std::sin(kPi * m / (2.0 * N)), 2));
  }
  return t;
}

std::once_flag fftw_mpi_once;

}  // namespace

FftWorkspace::~FftWorkspace() {
  if (data) fftw_free(data);
}

SpectralSolver::SpectralSolver(const Domain& d, const Slab& slab, Variable var, FftPlanning planning,
                               std::shared_ptr<FftWorkspace> workspace)
    : workspace_(std::move(workspace)) {
  std::call_once(fftw_mpi_once, [] { fftw_mpi_init(); });
  AxisTransform t[3] = {axis_transform(d, 0, var), axis_transform(d, 1, var), axis_transform(d, 2, var)};
  for (int a = 0; a < 3; ++a) {
    first_[a] = t[a].first;
    count_[a] = t[a].n;
    eig_[a] = t[a].eig;
    norm_ *= t[a].norm;
  }
  // Local z unknowns: the slab (z periodic or a single rank; decompose() enforces it).
  count_[2] = slab.ranks > 1 ? slab.nz : t[2].n;
  n_[0] = t[2].n;
  n_[1] = t[1].n;
  n_[2] = t[0].n;
  const unsigned flags = planning == FftPlanning::kMeasure ? FFTW_MEASURE : FFTW_ESTIMATE;
  if (!d.wall(0) && d.wall(1) && !d.wall(2)) {
    channel_ = true;
    neumann_y_ = var == kPressure;
    // The y operator's end rows: p mirrored (-1), v = 0 on the wall face (-2), u and w mirrored with a
    // change of sign (-3).
    end_diag_ = var == kPressure ? -1.0 : (var == 1 ? -2.0 : -3.0);
    inv_l2_ = 1.0 / (d.spacing * d.spacing);
    plan_channel(slab, flags, d.cells[1]);
    return;
  }
  ptrdiff_t local_n0 = 0, local_0_start = 0;
  const ptrdiff_t block0 = slab.ranks > 1 ? slab.nz : n_[0];
  const ptrdiff_t alloc =
      fftw_mpi_local_size_many_transposed(3, n_, 1, block0, FFTW_MPI_DEFAULT_BLOCK, slab.comm, &local_n0,
                                          &local_0_start, &local_n1_, &local_1_start_);
  if (local_n0 != count_[2] || local_0_start != (slab.ranks > 1 ? slab.z_begin : 0))
    throw std::logic_error("SpectralSolver: FFTW's slab distribution differs from the domain's");
  buffer_ = fftw_alloc_real(static_cast<std::size_t>(std::max<ptrdiff_t>(alloc, 1)));
  // FFTW_MEASURE overwrites the buffer while planning: plan before any data is in it (always the case here).
  const fftw_r2r_kind fwd[3] = {t[2].forward, t[1].forward, t[0].forward};
  const fftw_r2r_kind bwd[3] = {t[2].backward, t[1].backward, t[0].backward};
  forward_ = fftw_mpi_plan_many_r2r(3, n_, 1, block0, FFTW_MPI_DEFAULT_BLOCK, buffer_, buffer_, slab.comm,
                                    fwd, flags | FFTW_MPI_TRANSPOSED_OUT);
  // With FFTW_MPI_TRANSPOSED_IN the input's first dimension is y: block and tblock swap roles.
  backward_ = fftw_mpi_plan_many_r2r(3, n_, 1, FFTW_MPI_DEFAULT_BLOCK, block0, buffer_, buffer_, slab.comm,
                                     bwd, flags | FFTW_MPI_TRANSPOSED_IN);
  if (!forward_ || !backward_) throw std::runtime_error("SpectralSolver: FFTW could not plan the transforms");
}

void SpectralSolver::plan_channel(const Slab& slab, unsigned flags, int cells_y) {
  const ptrdiff_t nx = count_[0], m = count_[1], nzl = count_[2], nz = n_[0], nk = nx / 2 + 1;
  const ptrdiff_t block0 = slab.ranks > 1 ? slab.nz : nz;
  const ptrdiff_t dims[2] = {nz, nk};
  ptrdiff_t local_n0 = 0, local_0_start = 0;
  // The transpose moves [z][kx] blocks of 2 m doubles (a y column of complex values); the work array is
  // sized for the largest m of the grid (cells_y, the cell-centred variables), so that one serves all.
  auto work_doubles = [&](ptrdiff_t rows) {
    return fftw_mpi_local_size_many_transposed(2, dims, 2 * rows, block0, FFTW_MPI_DEFAULT_BLOCK, slab.comm,
                                               &local_n0, &local_0_start, &kx_count_, &kx_begin_);
  };
  const ptrdiff_t largest = work_doubles(cells_y);
  const ptrdiff_t alloc = work_doubles(m);
  if (local_n0 != nzl || local_0_start != (slab.ranks > 1 ? slab.z_begin : 0))
    throw std::logic_error("SpectralSolver: FFTW's slab distribution differs from the domain's");
  if (!workspace_) workspace_ = std::make_shared<FftWorkspace>();
  if (!workspace_->data) {
    workspace_->size = std::max(std::max(largest, alloc), ptrdiff_t{1});
    workspace_->data = fftw_alloc_real(static_cast<std::size_t>(workspace_->size));
  } else if (workspace_->size < alloc) {
    throw std::logic_error("SpectralSolver: the shared workspace is smaller than this grid needs");
  }
  work_ = workspace_->data;
  buffer_ = fftw_alloc_real(static_cast<std::size_t>(std::max<ptrdiff_t>(nx * m * nzl, 1)));
  auto* w = reinterpret_cast<fftw_complex*>(work_);
  // r2c along x: real [z][y][x] -> complex [z][kx][y] (y innermost: the transpose's unit).
  const fftw_iodim64 x_dim{nx, 1, m};
  const fftw_iodim64 x_loops[2] = {{nzl, nx * m, nk * m}, {m, nx, 1}};
  r2c_ = fftw_plan_guru64_dft_r2c(1, &x_dim, 2, x_loops, buffer_, w, flags);
  to_k_ = fftw_mpi_plan_many_transpose(nz, nk, 2 * m, block0, FFTW_MPI_DEFAULT_BLOCK, work_, work_, slab.comm,
                                       flags);
  if (kx_count_ > 0) {  // [kx][z][y]: DFT along z, for every local kx and y
    const fftw_iodim64 z_dim{nz, m, m};
    const fftw_iodim64 z_loops[2] = {{kx_count_, nz * m, nz * m}, {m, 1, 1}};
    dft_z_ = fftw_plan_guru64_dft(1, &z_dim, 2, z_loops, w, w, FFTW_FORWARD, flags);
    idft_z_ = fftw_plan_guru64_dft(1, &z_dim, 2, z_loops, w, w, FFTW_BACKWARD, flags);
  }
  from_k_ = fftw_mpi_plan_many_transpose(nk, nz, 2 * m, FFTW_MPI_DEFAULT_BLOCK, block0, work_, work_,
                                         slab.comm, flags);
  const fftw_iodim64 r_dim{nx, m, 1};
  const fftw_iodim64 r_loops[2] = {{nzl, nk * m, nx * m}, {m, 1, nx}};
  c2r_ = fftw_plan_guru64_dft_c2r(1, &r_dim, 2, r_loops, w, buffer_, flags);
  sweep_.assign(static_cast<std::size_t>(m * nz), 0.0);
  if (neumann_y_) {  // the singular k = 0 column, by the DCT of the table
    column_.assign(static_cast<std::size_t>(m), 0.0);
    dct_ = fftw_plan_r2r_1d(static_cast<int>(m), column_.data(), column_.data(), FFTW_REDFT10, flags);
    idct_ = fftw_plan_r2r_1d(static_cast<int>(m), column_.data(), column_.data(), FFTW_REDFT01, flags);
  }
  if (!r2c_ || !to_k_ || !from_k_ || !c2r_ || (kx_count_ > 0 && (!dft_z_ || !idft_z_)) ||
      (neumann_y_ && (!dct_ || !idct_)))
    throw std::runtime_error("SpectralSolver: FFTW could not plan the transforms");
}

void SpectralSolver::solve_channel(double c, bool poisson) {
  const ptrdiff_t nx = count_[0], m = count_[1], nz = n_[0];
  fftw_execute(r2c_);
  fftw_execute(to_k_);
  if (dft_z_) fftw_execute(dft_z_);
  // Per (kx, kz): (alpha + beta L_y) y = scale f, L_y the 3-point operator with the mirror-ghost end rows,
  // alpha = sigma, beta = 1 (Poisson) or alpha = 1 - c sigma, beta = -c (Helmholtz), sigma = lx + lz.
  // Diagonally dominant (strictly but for the singular column), so Thomas needs no pivoting. The sweep
  // runs along y for all kz at once (independent recurrences: no latency chain).
  const double scale = 1.0 / static_cast<double>(nx * nz);
  const double beta = poisson ? 1.0 : -c, off = beta * inv_l2_;
  const double g = end_diag_ + 2.0;  // the end rows' change of the interior diagonal -2
  const auto& ez = eig_[2];
  double* sw = sweep_.data();
  for (ptrdiff_t i = 0; i < kx_count_; ++i) {
    const ptrdiff_t kx = kx_begin_ + i;
    const double lx = eig_[0][static_cast<std::size_t>(kx)];
    double* base = work_ + 2 * i * nz * m;
    const bool singular = poisson && neumann_y_ && kx == 0;
    const ptrdiff_t kz0 = singular ? 1 : 0;
    // The kz run in blocks: a kz's column of y is contiguous and the next kz's lies 2m doubles further,
    // so with all kz at once every j touched nz lines one stride apart, and at m = 256 (a stride of 4 KB:
    // one L1 set) they evicted each other. A block of kBlock recurrences keeps them apart in the cache
    // and still interleaved (no latency chain); each recurrence's arithmetic is unchanged, bit for bit.
    constexpr ptrdiff_t kBlock = 8;
    for (ptrdiff_t kb = kz0; kb < nz; kb += kBlock) {
      const ptrdiff_t ke = std::min(nz, kb + kBlock);
      for (ptrdiff_t j = 0; j < m; ++j) {
        const double dj = -2.0 + (j == 0 ? g : 0.0) + (j == m - 1 ? g : 0.0);
        double* swj = sw + j * nz;
        const double* swp = sw + (j - 1) * nz;
        for (ptrdiff_t kz = kb; kz < ke; ++kz) {
          const double sigma = lx + ez[static_cast<std::size_t>(kz)];
          const double diag = (poisson ? sigma : 1.0 - c * sigma) + beta * dj * inv_l2_;
          double* f = base + 2 * (kz * m + j);
          if (j == 0) {
            const double q = 1.0 / diag;
            swj[kz] = off * q;
            f[0] *= scale * q;
            f[1] *= scale * q;
          } else {
            const double q = 1.0 / (diag - off * swp[kz]);
            swj[kz] = off * q;
            f[0] = (scale * f[0] - off * f[-2]) * q;
            f[1] = (scale * f[1] - off * f[-1]) * q;
          }
        }
      }
      for (ptrdiff_t j = m - 2; j >= 0; --j) {
        const double* swj = sw + j * nz;
        for (ptrdiff_t kz = kb; kz < ke; ++kz) {
          double* f = base + 2 * (kz * m + j);
          f[0] -= swj[kz] * f[2];
          f[1] -= swj[kz] * f[3];
        }
      }
    }
    if (singular) {  // kz = 0: the DCT along y, the mean mode set to zero
      const auto& ey = eig_[1];
      const double s = scale / (2.0 * static_cast<double>(m));
      for (int part = 0; part < 2; ++part) {
        for (ptrdiff_t j = 0; j < m; ++j) column_[static_cast<std::size_t>(j)] = base[2 * j + part];
        fftw_execute(dct_);
        for (ptrdiff_t j = 0; j < m; ++j) {
          const double e = ey[static_cast<std::size_t>(j)];
          column_[static_cast<std::size_t>(j)] =
              e == 0.0 ? 0.0 : column_[static_cast<std::size_t>(j)] * s / e;
        }
        fftw_execute(idct_);
        for (ptrdiff_t j = 0; j < m; ++j) base[2 * j + part] = column_[static_cast<std::size_t>(j)];
      }
    }
  }
  if (idft_z_) fftw_execute(idft_z_);
  fftw_execute(from_k_);
  fftw_execute(c2r_);
}

SpectralSolver::~SpectralSolver() {
  for (fftw_plan p : {forward_, backward_, r2c_, to_k_, dft_z_, idft_z_, from_k_, c2r_, dct_, idct_})
    if (p) fftw_destroy_plan(p);
  if (buffer_) fftw_free(buffer_);
}

void SpectralSolver::solve_poisson(const Field& f, Field& x) {
  solve(f, x, 0.0, true);
}

void SpectralSolver::solve_helmholtz(const Field& f, Field& x, double c) {
  if (!(c > 0)) throw std::invalid_argument("solve_helmholtz: the coefficient must be > 0");
  solve(f, x, c, false);
}

void SpectralSolver::solve(const Field& f, Field& x, double c, bool poisson) {
  const int nx = count_[0], ny = count_[1], nz = count_[2];
  const int fx = first_[0], fy = first_[1], fz = first_[2];
  // Gather the unknowns into FFTW's row-major [z][y][x] layout.
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j) {
      const double* src = f.data() + f.index(fx, j + fy, k + fz);
      double* dst = buffer_ + (static_cast<ptrdiff_t>(k) * ny + j) * nx;
      for (int i = 0; i < nx; ++i) dst[i] = src[i];
    }
  solve_input(x, c, poisson);
}

void SpectralSolver::solve_input(Field& x, double c, bool poisson) {
  if (channel_) {
    solve_channel(c, poisson);
    scatter(x);
    return;
  }
  const int nx = count_[0];
  fftw_execute(forward_);
  // Transposed layout: [y (local)][z][x].
  const double scale = 1.0 / norm_;
  const auto& ex = eig_[0];
  const auto& ey = eig_[1];
  const auto& ez = eig_[2];
  const ptrdiff_t n0 = n_[0];
  for (ptrdiff_t j = 0; j < local_n1_; ++j) {
    const double lj = ey[static_cast<std::size_t>(j + local_1_start_)];
    for (ptrdiff_t k = 0; k < n0; ++k) {
      const double ljk = lj + ez[static_cast<std::size_t>(k)];
      double* row = buffer_ + (j * n0 + k) * nx;
      if (poisson) {
        for (int i = 0; i < nx; ++i) {
          const double e = ljk + ex[static_cast<std::size_t>(i)];
          row[i] = e == 0.0 ? 0.0 : row[i] * scale / e;
        }
      } else {
        for (int i = 0; i < nx; ++i) row[i] *= scale / (1.0 - c * (ljk + ex[static_cast<std::size_t>(i)]));
      }
    }
  }
  fftw_execute(backward_);
  scatter(x);
}

void SpectralSolver::scatter(Field& x) const {
  const int nx = count_[0], ny = count_[1], nz = count_[2];
  const int fx = first_[0], fy = first_[1], fz = first_[2];
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j) {
      const double* src = buffer_ + (static_cast<ptrdiff_t>(k) * ny + j) * nx;
      double* dst = &x(fx, j + fy, k + fz);
      for (int i = 0; i < nx; ++i) dst[i] = src[i];
    }
}

SpectralSolver::InputLayout SpectralSolver::input_layout() const {
  const std::ptrdiff_t nx = count_[0], ny = count_[1];
  return {buffer_, -first_[0] - first_[1] * nx - first_[2] * nx * ny, nx, nx * ny};
}

void SpectralSolver::solve_poisson_input(Field& x) {
  solve_input(x, 0.0, true);
}

void SpectralSolver::solve_helmholtz_input(Field& x, double c) {
  if (!(c > 0)) throw std::invalid_argument("solve_helmholtz: the coefficient must be > 0");
  solve_input(x, c, false);
}

int fft_friendly_cells(double ideal) {
  auto smooth = [](int n) {
    for (int p : {2, 3, 5})
      while (n % p == 0) n /= p;
    return n == 1;
  };
  int best = 4;
  for (int n = 4; n < 2 * ideal + 8; ++n)
    if (smooth(n) && std::abs(n - ideal) < std::abs(best - ideal)) best = n;
  return best;
}

bool load_fft_wisdom(const std::string& path, MPI_Comm comm) {
  std::call_once(fftw_mpi_once, [] { fftw_mpi_init(); });
  int rank = 0, ok = 0;
  MPI_Comm_rank(comm, &rank);
  if (rank == 0) ok = fftw_import_wisdom_from_filename(path.c_str());
  MPI_Bcast(&ok, 1, MPI_INT, 0, comm);
  if (ok) fftw_mpi_broadcast_wisdom(comm);
  return ok != 0;
}

void save_fft_wisdom(const std::string& path, MPI_Comm comm) {
  fftw_mpi_gather_wisdom(comm);
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  if (rank != 0) return;
  const std::string tmp = path + ".tmp";
  if (!fftw_export_wisdom_to_filename(tmp.c_str()) || std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error(path + ": cannot write the FFTW wisdom");
}

}  // namespace rheobed::dns
