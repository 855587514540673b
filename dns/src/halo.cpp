#include "rheobed/dns/halo.hpp"

namespace rheobed::dns {

void fill_ghosts(Field& f, Variable var, const Domain& domain_, const Slab& slab_) {
  const int n[3] = {f.nx(), f.ny(), f.nz()};
  // Wall value of a tangential velocity component on each side of each axis.
  auto wall_value = [&](int axis, int side) {
    if (axis != 1 || var < 0) return 0.0;
    return side == 0 ? domain_.lower_wall_velocity[var] : domain_.upper_wall_velocity[var];
  };
  auto fill_axis = [&](int axis, auto&& at) {
    // at(a, b, idx) -> reference to f at index idx along `axis`, (a, b) the other two indices.
    const int oa = axis == 0 ? 1 : 0, ob = axis == 2 ? 1 : 2;
    const int na = n[oa] + 2, nb = n[ob] + 2;
    const int N = n[axis];
    for (int b = -1; b < nb - 1; ++b)
      for (int a = -1; a < na - 1; ++a) {
        if (!domain_.wall(axis)) {
          at(a, b, -1) = at(a, b, N - 1);
          at(a, b, N) = at(a, b, 0);
        } else if (var == axis) {  // normal velocity: faces 0 and N are the walls
          at(a, b, 0) = 0.0;
          at(a, b, N) = 0.0;
          at(a, b, -1) = -at(a, b, 1);
        } else if (var == kPressure) {  // Neumann
          at(a, b, -1) = at(a, b, 0);
          at(a, b, N) = at(a, b, N - 1);
        } else {  // tangential velocity: mirror about the wall value
          at(a, b, -1) = 2.0 * wall_value(axis, 0) - at(a, b, 0);
          at(a, b, N) = 2.0 * wall_value(axis, 1) - at(a, b, N - 1);
        }
      }
  };
  fill_axis(0, [&](int a, int b, int i) -> double& { return f(i, a, b); });
  fill_axis(1, [&](int a, int b, int j) -> double& { return f(a, j, b); });
  if (slab_.ranks == 1) {
    fill_axis(2, [&](int a, int b, int k) -> double& { return f(a, b, k); });
    return;
  }
  // z halos between slabs (z periodic with > 1 rank): whole planes, ghosts of x and y included.
  const int plane = static_cast<int>(f.stride_z());
  const int nz = f.nz();
  MPI_Sendrecv(&f(-1, -1, nz - 1), plane, MPI_DOUBLE, slab_.upper, 11, &f(-1, -1, -1), plane, MPI_DOUBLE,
               slab_.lower, 11, slab_.comm, MPI_STATUS_IGNORE);
  MPI_Sendrecv(&f(-1, -1, 0), plane, MPI_DOUBLE, slab_.lower, 12, &f(-1, -1, nz), plane, MPI_DOUBLE,
               slab_.upper, 12, slab_.comm, MPI_STATUS_IGNORE);
}

}  // namespace rheobed::dns
