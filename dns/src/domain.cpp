#include "rheobed/dns/domain.hpp"

namespace rheobed::dns {

Slab decompose(const Domain& d, MPI_Comm comm) {
  for (int a = 0; a < 3; ++a)
    if (d.cells[a] < 1)
      throw std::invalid_argument("domain.cells: expected >= 1 cell on every axis, got " +
                                  std::to_string(d.cells[a]) + " on axis " + "xyz"[a]);
  for (int a = 0; a < 3; ++a)
    if (d.wall(a) && d.cells[a] < 2)
      throw std::invalid_argument(std::string("domain.cells: a wall axis needs >= 2 cells (axis ") +
                                  "xyz"[a] + ")");
  if (!(d.spacing > 0)) throw std::invalid_argument("domain: cell spacing must be > 0");
  for (int c : {1})
    if (d.lower_wall_velocity[c] != 0 || d.upper_wall_velocity[c] != 0)
      throw std::invalid_argument("walls: the wall-normal (y) component of a wall velocity must be 0");
  if (!d.wall(1) &&
      (d.lower_wall_velocity != std::array<double, 3>{} || d.upper_wall_velocity != std::array<double, 3>{}))
    throw std::invalid_argument("walls: moving walls need domain.boundaries[1] = \"wall\"");
  Slab s;
  s.comm = comm;
  MPI_Comm_rank(comm, &s.rank);
  MPI_Comm_size(comm, &s.ranks);
  if (d.cells[2] % s.ranks != 0)
    throw std::invalid_argument("domain.cells: N_z = " + std::to_string(d.cells[2]) +
                                " is not divisible by the " + std::to_string(s.ranks) + " MPI ranks");
  if (s.ranks > 1 && d.wall(2))
    throw std::invalid_argument(
        "domain.boundaries: with more than one MPI rank the z axis (the slab axis) must be periodic");
  s.nz = d.cells[2] / s.ranks;
  s.z_begin = s.rank * s.nz;
  s.lower = (s.rank + s.ranks - 1) % s.ranks;
  s.upper = (s.rank + 1) % s.ranks;
  return s;
}

}  // namespace rheobed::dns
