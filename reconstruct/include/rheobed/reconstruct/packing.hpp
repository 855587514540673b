// Random dense packings of monodisperse spheres at an exact volume fraction, for the synthetic
// laser-sheet renderer (render.hpp).
//
// Method: N = round(phi V / (pi d^3 / 6)) centres placed uniformly at random in a box periodic in all
// three directions; one box length (by default y) is then adjusted so that N pi d^3 / 6 / V = phi exactly;
// the harmonic overlap energy E = 1/2 sum_pairs max(0, d - r)^2 is minimised with FIRE (Bitzek et al.
// 2006, in the FIRE 2.0 form of Guenole et al. 2020: semi-implicit Euler, velocity mixing, back-step on
// uphill moves) over Verlet pair lists built from cell lists, until the largest overlap is below
// `max_overlap` d. Below random close packing (~0.64) the minimum has zero energy and this converges in
// a few hundred to a few thousand iterations; at or above it the packing jams and the call throws.
// The result is a "quenched" packing (random positions relaxed to no overlap), not a sedimented one.
//
// Deterministic: the same options give bit-identical centres on the same build (the random numbers
// come from std::mt19937_64 through our own uniform mapping, not a library distribution).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace rheobed::reconstruct {

struct PackingOptions {
  double diameter = 1.0;                     // d (any length unit; the result is in the same unit)
  double phi = 0.6;                          // target volume fraction, 0 < phi < 0.74
  std::array<double, 3> lo = {0, 0, 0};      // box corner
  std::array<double, 3> length = {0, 0, 0};  // requested box lengths (each >= 2 d after adjustment)
  int adjust_axis = 1;                       // the axis whose length is adjusted to make phi exact
  std::uint64_t seed = 1;
  double max_overlap = 1e-3;    // converged when every overlap d - r < max_overlap * d
  int max_iterations = 100000;  // std::runtime_error beyond this
};

struct Packing {
  std::vector<std::array<double, 3>> centres;  // in [lo, lo + length) per axis
  std::array<double, 3> lo = {0, 0, 0};
  std::array<double, 3> length = {0, 0, 0};  // the adjusted box
  double diameter = 0;
  double phi = 0;          // N pi d^3 / 6 / (Lx Ly Lz) of the adjusted box
  double max_overlap = 0;  // largest d - r over all pairs (periodic minimum image) [units of d]
  int iterations = 0;      // FIRE iterations used
};

// Throws std::invalid_argument for bad options (non-positive d, phi outside (0, 0.74), a box length
// below 2 d, fewer than 2 spheres) and std::runtime_error if FIRE does not converge.
Packing pack_spheres(const PackingOptions& options);

// Largest overlap (d - r) / d over all pairs of `packing` under the periodic minimum image; 0 if none.
// Independent of the minimiser (all pairs within d found through a cell list), for checks.
double max_overlap(const Packing& packing);

}  // namespace rheobed::reconstruct
