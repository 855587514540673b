// Ghost layers of a staggered field: periodic copies, MPI halos between z-slabs, and wall conditions
// (normal velocity zero on the wall faces; tangential velocity mirrored about the wall value,
// u_ghost = 2 U_wall - u; pressure mirrored, i.e. Neumann).
#pragma once

#include "rheobed/dns/domain.hpp"
#include "rheobed/dns/field.hpp"
#include "rheobed/dns/spectral_solver.hpp"

namespace rheobed::dns {

// Collective over slab.comm when it has more than one rank.
void fill_ghosts(Field& f, Variable var, const Domain& domain, const Slab& slab);

}  // namespace rheobed::dns
