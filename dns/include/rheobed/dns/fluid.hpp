// The incompressible Navier-Stokes solver of the DNS engine (DESIGN.md §5): uniform staggered grid,
// low-storage RK3 (Wray: alpha = 4/15, 1/15, 1/6; gamma = 8/15, 5/12, 3/4; zeta = 0, -17/60, -5/12),
// explicit convection in flux form, Crank-Nicolson (or explicit) viscous terms, and a pressure projection
// per stage with the FFT solvers of spectral_solver.hpp. One RK3 stage:
//   N^k   = -div(u u) [+ nu lap u, explicit diffusion]
//   u*    = u + dt (gamma_k N^k + zeta_k N^{k-1}) - 2 alpha_k dt grad p + 2 alpha_k dt F/rho
//           [+ alpha_k nu dt lap (u* + u), Crank-Nicolson: a Helmholtz solve]
//   lap phi = div u* / (2 alpha_k dt),  u = u* - 2 alpha_k dt grad phi,
//   p     = p + phi [- alpha_k nu dt lap phi, Crank-Nicolson]
// Driving: a constant body force F_x [N/m^3] (> 0 drives +x), or a constant flow rate per unit width,
// held by a uniform correction of u after each projection whose equivalent force is reported.
// Walls: no-slip with mirror ghosts (u_ghost = 2 U_wall - u), optionally moving (y walls, Couette).
#pragma once

#include <array>
#include <limits>
#include <memory>
#include <optional>

#include "rheobed/dns/domain.hpp"
#include "rheobed/dns/field.hpp"
#include "rheobed/dns/spectral_solver.hpp"

namespace rheobed::dns {

class ImmersedBoundary;

// Called by Fluid::step after each RK stage's projection (u^k final at the unknowns; the ghosts are refilled
// at the next stage's start, so an observer reads interior values only, as the IBM and FreeBodies do):
// where bodies coupled through immersed boundaries take their hydrodynamic forces and move (DESIGN.md §5
// steps 6-8).
class StageObserver {
 public:
  virtual ~StageObserver() = default;
  virtual void end_of_stage(int stage, double alpha, double dt) = 0;
};

enum class Diffusion { kCrankNicolson, kExplicit };

struct FluidOptions {
  double density = 1000.0;  // rho_f [kg/m^3]
  double viscosity = 1e-3;  // eta_f [Pa s]
  Diffusion diffusion = Diffusion::kCrankNicolson;
  double body_force = 0.0;          // F_x [N/m^3]
  std::optional<double> flow_rate;  // hold q = <int u dy> [m^2/s] instead (y walls)
  FftPlanning fft_planning = FftPlanning::kEstimate;
};

// Memory of the flow solver per cell and rank [bytes], measured with bench-fluid-step (docs/dns.md:
// 128 explicit, 152 Crank-Nicolson on 1 rank; 148 and 170 on 2) and rounded up; rank 0 also gathers the
// four fields for each output (32 bytes per cell of the whole grid).
inline constexpr double fluid_bytes_per_cell(Diffusion d) {
  return d == Diffusion::kCrankNicolson ? 180.0 : 160.0;
}
inline constexpr double kOutputBytesPerCell = 32.0;

// The explicit-diffusion step limit: RK3's real-axis stability bound 2.51 over the largest eigenvalue
// 12 nu/lambda^2 of the 3-D Laplacian, with CaNS's safety margin: dt <= 1.65 lambda^2/(12 nu).
double viscous_step_limit(double spacing, double kinematic_viscosity);

struct FluidDiagnostics {
  double flow_rate = 0;         // <int_0^{L_y} u dy> over x, z [m^2/s]
  double wall_shear_lower = 0;  // eta du/dy at y = 0 [Pa]
  double wall_shear_upper = 0;  // eta du/dy at y = L_y [Pa]
  double kinetic_energy = 0;    // 1/2 rho sum |u|^2 lambda^3 [J]
  double max_divergence = 0;    // max |div u| [1/s]
  double max_velocity = 0;      // max |u|+|v|+|w| [m/s]
};

// Wall-clock time spent in one Fluid since construction [s] (MPI_Wtime), for the benchmarks.
struct FluidTimers {
  double poisson = 0, helmholtz = 0, total = 0;
};

class Fluid {
 public:
  Fluid(const Domain& domain, const Slab& slab, const FluidOptions& options);

  // One RK3 step of size dt [s].
  void step(double dt);
  // The CFL step cfl lambda / max(|u|+|v|+|w|) (inf at rest), limited by the viscous bound when explicit.
  double stable_dt(double cfl) const { return stable_dt(cfl, diagnostics()); }
  // The same from diagnostics already at hand (one pass over the fields per step in a run).
  double stable_dt(double cfl, const FluidDiagnostics& current) const;
  FluidDiagnostics diagnostics() const;  // collective over the slab's communicator

  // Fills ghosts: periodic copies, MPI halos in z, wall mirrors.
  void fill_ghosts(Field& f, Variable var) const;
  void fill_all_ghosts();

  std::array<Field, 3> u;  // velocity components on their faces [m/s]
  // Kinematic pressure p/rho [m^2/s^2], after a step that of the last RK stage: second order at
  // t + 5/6 dt, the midpoint of that stage's interval [t + 2/3 dt, t + dt], not at t + dt (first order
  // there; tests/dns/test_fluid.cpp, Taylor-Green).
  Field p;
  const FluidTimers& timers() const { return timers_; }
  double forcing() const { return forcing_; }  // the body force in use [N/m^3] (flow-rate driving adjusts it)
  void set_forcing(double f) { forcing_ = f; }
  const Domain& domain() const { return domain_; }
  const Slab& slab() const { return slab_; }
  const FluidOptions& options() const { return options_; }
  // Immersed boundaries forced inside every stage (ibm.hpp; DESIGN.md §5 stage order 2-4): the forcing of
  // the predicted velocity before the Helmholtz solve, then forcing_iterations - 1 corrections of u*.
  // Not owned; nullptr (the default): a flow without bodies, on the path without any of it.
  void set_immersed_boundary(ImmersedBoundary* ibm) { ibm_ = ibm; }
  void set_stage_observer(StageObserver* observer) { observer_ = observer; }  // not owned; nullptr: none
  // First interior unknown per axis of component c (1 for the normal component on a wall axis).
  int first(int c, int axis) const { return (axis == c && domain_.wall(axis)) ? 1 : 0; }

 private:
  // scale div v at the cell centres into a solver input (and into *copy when given).
  void divergence(const std::array<Field, 3>& v, double scale, const SpectralSolver::InputLayout& out,
                  Field* copy) const;
  double bulk_velocity() const;
  // The Crank-Nicolson right-hand side's moving-wall values (into a solver input).
  void lift_moving_walls(const SpectralSolver::InputLayout& out, int c, double alpha_nu_dt);
  // The immersed boundaries' forcing of component c's predictor (rhs_[c]) in a stage of weight 2 alpha dt.
  void force_predictor(int c, double alpha, double dt);

  Domain domain_;
  Slab slab_;
  FluidOptions options_;
  double nu_;
  double forcing_;
  FluidTimers timers_;
  std::array<Field, 3> previous_, rhs_;
  Field div_, phi_;
  std::array<std::unique_ptr<SpectralSolver>, 3> helmholtz_;  // Crank-Nicolson only
  std::unique_ptr<SpectralSolver> poisson_;
  ImmersedBoundary* ibm_ = nullptr;
  StageObserver* observer_ = nullptr;
};

}  // namespace rheobed::dns
