#include "rheobed/dns/inner_fluid.hpp"

#include <algorithm>
#include <cmath>

namespace rheobed::dns {

void inner_fluid_integrals(const Fluid& fluid, const std::vector<ImmersedBody>& bodies,
                           std::vector<Vec3>& linear, std::vector<Vec3>& angular) {
  const Domain& d = fluid.domain();
  const Slab& slab = fluid.slab();
  const double l = d.spacing, cell = l * l * l;
  linear.assign(bodies.size(), {});
  angular.assign(bodies.size(), {});
  // The signed distances phi at the corners of the faces' control volumes, once per lattice point: the
  // corners of component c's faces form a lattice (corner index m along axis a at (m + s_a - 1/2) lambda,
  // s_a = 0 on c's own axis, 1/2 otherwise), each shared by 8 faces.
  // (max(-phi, 0) and |phi| of each, which the faces' fractions sum.)
  std::vector<double> solid_part, magnitude;
  std::vector<int> face[3];
  std::vector<unsigned char> here_face[3];
  std::vector<double> arm[3];
  std::vector<double> corner_offset[3];
  for (std::size_t b = 0; b < bodies.size(); ++b) {
    const ImmersedBody& body = bodies[b];
    const double R = body.radius;
    for (int c = 0; c < 3; ++c) {
      const Field& u = fluid.u[c];
      int lo[3], hi[3];
      double shift[3];
      for (int a = 0; a < 3; ++a) {
        shift[a] = a == c ? 0.0 : 0.5;
        const double centre = body.x[a] / l - shift[a];
        lo[a] = static_cast<int>(std::floor(centre - R / l - 1));
        hi[a] = static_cast<int>(std::ceil(centre + R / l + 1));
      }
      if (slab.ranks > 1) {  // a sphere none of whose planes is this slab's (periodic z) adds nothing here
        bool here = false;
        for (int k = lo[2]; k <= hi[2] && !here; ++k) {
          const int w = ((k % d.cells[2]) + d.cells[2]) % d.cells[2];
          here = w >= slab.z_begin && w < slab.z_begin + slab.nz;
        }
        if (!here) continue;
      }
      // Per axis, once per body and component (not per face: the modulo and the wall and slab tests were
      // two integer divisions a face and axis): each index's face in this rank's field, whether there is
      // one, and the lever arm's component.
      for (int a = 0; a < 3; ++a) {
        const int n = d.cells[a], count = hi[a] - lo[a] + 1;
        face[a].resize(static_cast<std::size_t>(count));
        here_face[a].resize(static_cast<std::size_t>(count));
        arm[a].resize(static_cast<std::size_t>(count));
        for (int t = 0; t < count; ++t) {
          const int idx = lo[a] + t;
          int m = idx;
          bool ok = true;
          if (d.wall(a))
            ok = idx >= fluid.first(c, a) && idx < n;
          else
            m = ((idx % n) + n) % n;
          if (a == 2 && slab.ranks > 1) {  // faces of this rank's planes only (z periodic across slabs)
            ok = ok && m >= slab.z_begin && m < slab.z_begin + slab.nz;
            m -= slab.z_begin;
          }
          face[a][static_cast<std::size_t>(t)] = m;
          here_face[a][static_cast<std::size_t>(t)] = ok ? 1 : 0;
          arm[a][static_cast<std::size_t>(t)] = (idx + shift[a]) * l - body.x[a];
        }
      }
      // The rows of faces the sphere covers are read after the lattice is built: ask for them now, so that
      // their cache lines arrive while the lattice's square roots are computed (the loads of u were the
      // function's largest stall in a bed, whose fields do not sit in cache). Three lines per row cover
      // the sphere's chord at d_p/lambda <= 24; prefetching changes no value.
      {
        const int count0 = hi[0] - lo[0] + 1;
        const double reach2 = (R + l) * (R + l);
        for (int tk = 0; tk <= hi[2] - lo[2]; ++tk) {
          if (!here_face[2][static_cast<std::size_t>(tk)]) continue;
          for (int tj = 0; tj <= hi[1] - lo[1]; ++tj) {
            const double ry = arm[1][static_cast<std::size_t>(tj)], rz = arm[2][static_cast<std::size_t>(tk)];
            if (!here_face[1][static_cast<std::size_t>(tj)] || ry * ry + rz * rz > reach2) continue;
            for (const int t : {count0 / 4, count0 / 2, (3 * count0) / 4})
              __builtin_prefetch(u.data() + u.index(face[0][static_cast<std::size_t>(t)],
                                                    face[1][static_cast<std::size_t>(tj)],
                                                    face[2][static_cast<std::size_t>(tk)]));
          }
        }
      }
      const int n0 = hi[0] - lo[0] + 2, n1 = hi[1] - lo[1] + 2, n2 = hi[2] - lo[2] + 2;
      solid_part.resize(static_cast<std::size_t>(n0) * n1 * n2);
      magnitude.resize(solid_part.size());
      // The corners' offsets from the centre along each axis. The unwrapped indices run around the
      // centre: the offset is already the minimum image.
      const int n_corner[3] = {n0, n1, n2};
      for (int a = 0; a < 3; ++a) {
        corner_offset[a].resize(static_cast<std::size_t>(n_corner[a]));
        for (int m = 0; m < n_corner[a]; ++m)
          corner_offset[a][static_cast<std::size_t>(m)] = (lo[a] + m + shift[a] - 0.5) * l - body.x[a];
      }
      // Across slabs only the planes of this rank's faces are read (a face's corners: its plane and the
      // next): the lattice is cut to them (a sphere cut by the slab boundary had both ranks build all of it).
      int k_first = n2, k_last = -1;
      for (int t = 0; t <= hi[2] - lo[2]; ++t)
        if (here_face[2][static_cast<std::size_t>(t)]) {
          k_first = std::min(k_first, t);
          k_last = t + 1;
        }
      // A branch-free row (the sum in norm()'s order, (x^2 + y^2) + z^2): vectorised, where the sign test
      // of max(-phi, 0) was a branch mispredicted along every row that cuts the surface and the scalar
      // square root waited on it. This file is compiled with -fno-math-errno (dns/CMakeLists.txt): the
      // square root of a sum of squares needs no errno path, and with one the loop does not vectorise.
      const double* ox = corner_offset[0].data();
      for (int k = k_first; k <= k_last; ++k) {
        const double zz =
            corner_offset[2][static_cast<std::size_t>(k)] * corner_offset[2][static_cast<std::size_t>(k)];
        for (int j = 0; j < n1; ++j) {
          const double yy =
              corner_offset[1][static_cast<std::size_t>(j)] * corner_offset[1][static_cast<std::size_t>(j)];
          const std::size_t row = (static_cast<std::size_t>(k) * n1 + j) * n0;
          double* solid_row = solid_part.data() + row;
          double* magnitude_row = magnitude.data() + row;
          for (int i = 0; i < n0; ++i) {
            const double q = std::sqrt(ox[i] * ox[i] + yy + zz) - R;
            solid_row[i] = std::max(-q, 0.0);
            magnitude_row[i] = std::abs(q);
          }
        }
      }
      for (int k = lo[2]; k <= hi[2]; ++k) {
        const std::size_t tk = static_cast<std::size_t>(k - lo[2]);
        if (!here_face[2][tk]) continue;
        for (int j = lo[1]; j <= hi[1]; ++j) {
          const std::size_t tj = static_cast<std::size_t>(j - lo[1]);
          if (!here_face[1][tj]) continue;
          for (int i = lo[0]; i <= hi[0]; ++i) {
            const std::size_t ti = static_cast<std::size_t>(i - lo[0]);
            double solid = 0, total = 0;
            for (int corner = 0; corner < 8; ++corner) {
              const int ci = i - lo[0] + (corner & 1), cj = j - lo[1] + ((corner >> 1) & 1),
                        ck = k - lo[2] + ((corner >> 2) & 1);
              const std::size_t at = (static_cast<std::size_t>(ck) * n1 + cj) * n0 + ci;
              solid += solid_part[at];
              total += magnitude[at];
            }
            if (!(solid > 0) || !here_face[0][ti]) continue;  // wholly outside, or not this rank's face
            const Vec3 r{arm[0][ti], arm[1][tj], arm[2][tk]};
            const double alpha = solid / total;  // exactly 1 wholly inside
            const double value = alpha * u(face[0][ti], face[1][tj], face[2][tk]) * cell;
            linear[b] += Vec3::along(c, value);
            angular[b] += cross(r, Vec3::along(c, value));
          }
        }
      }
    }
  }
  if (slab.ranks == 1) return;
  // The partial sums of the slabs; reduce then broadcast, so that every rank has the same bits.
  std::vector<double> flat, sum(6 * bodies.size());
  flat.reserve(sum.size());
  for (std::size_t b = 0; b < bodies.size(); ++b)
    flat.insert(flat.end(),
                {linear[b].x, linear[b].y, linear[b].z, angular[b].x, angular[b].y, angular[b].z});
  MPI_Reduce(flat.data(), sum.data(), static_cast<int>(flat.size()), MPI_DOUBLE, MPI_SUM, 0, slab.comm);
  MPI_Bcast(sum.data(), static_cast<int>(sum.size()), MPI_DOUBLE, 0, slab.comm);
  for (std::size_t b = 0; b < bodies.size(); ++b) {
    linear[b] = {sum[6 * b], sum[6 * b + 1], sum[6 * b + 2]};
    angular[b] = {sum[6 * b + 3], sum[6 * b + 4], sum[6 * b + 5]};
  }
}

}  // namespace rheobed::dns
