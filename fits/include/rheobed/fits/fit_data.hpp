// FitData: the rheology points that the fits use, collected from one or more Profiles.
//
// Each Profile is one run. Rows are cleaned before any fit, and every dropped row is counted by reason:
//   non-finite J, mu or phi (NaN/inf; e.g. J where p_p = 0), negative J or mu, non-positive p_p (when the
//   column exists), exact duplicates of an earlier row, and rows flagged static_bed = 1 (unless kept). Rows
//   with J = 0 (the static bed, where
//   gamma_dot = 0 and mu is only bounded by the yield criterion) are kept in the data but never enter the
//   sqrt(J) regression or the correlation fits, which need a flowing point.
// When a run has a y_m column its rows are sorted by y (stable), so neighbouring bins stay neighbours for
// the block bootstrap; without y_m the rows are independent samples.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "rheobed/rheology/profile.hpp"

namespace rheobed::fits {

// Why rows were left out. Subnormal values (|x| < 2.2e-308, not 0) count as non-finite: no measurement
// resolves them and they overflow every ratio of the fits (I0/J). Values beyond kMaxFitValue are out of
// range: their squares overflow the fits' sums.
inline constexpr double kMaxFitValue = 1e100;
struct DropCounts {
  std::size_t non_finite = 0;    // NaN/inf (or subnormal) in J, mu or phi
  std::size_t negative = 0;      // J < 0, mu < 0 or phi < 0
  std::size_t out_of_range = 0;  // phi > 1, or J or mu above kMaxFitValue
  std::size_t bad_pressure = 0;  // p_p <= 0 or non-finite (when p_p_pa is present)
  std::size_t duplicate = 0;     // exact duplicate rows (y, J, mu, phi)
  std::size_t static_bed = 0;    // flagged static_bed = 1 (left out unless CollectOptions::keep_static)
  std::size_t total() const {
    return non_finite + negative + out_of_range + bad_pressure + duplicate + static_bed;
  }
  DropCounts& operator+=(const DropCounts& o);
};

struct RunInfo {
  std::string name;      // file name, or "run <k>"
  std::size_t rows = 0;  // rows in the input
  DropCounts dropped;
  bool has_y = false;
  double d_p = 0.0;          // particle diameter [m] from the scalar d_p_m, 0 if absent
  double bin_spacing = 0.0;  // median y spacing [m], 0 without y
};

struct FitData {
  // One entry per kept row, runs concatenated in input order, each run sorted by y when it has y.
  std::vector<double> J, mu, phi, y;
  // Standard errors of J, mu and phi (the Profile's J_std, mu_std, phi_std; NaN where a run lacks the
  // column): the errors-in-variables fits' inputs (sqrt_j.hpp).
  std::vector<double> J_std, mu_std, phi_std;
  std::vector<double> eta_s,
      tau_hydro_fraction;  // eta_s column (NaN if absent); tau_hydro/tau (NaN if absent)
  std::vector<int> run;    // index into runs
  std::vector<RunInfo> runs;
  bool has_hydro_contact = false;  // every run has tau_hydro_pa and tau_contact_pa

  std::size_t size() const { return J.size(); }
  DropCounts dropped() const;
  // Row indices of run r, in order.
  std::vector<std::size_t> rows_of_run(int r) const;
};

// The first of J_std, mu_std, phi_std that row i of `data` lacks (absent, not finite or not > 0), or
// nullptr: what the errors-in-variables fits need of every row they use.
const char* missing_standard_error(const FitData& data, std::size_t i);

struct CollectOptions {
  // Rows flagged static_bed = 1 (the image method's bed at rest, whose gamma_dot is PIV noise) are left
  // out unless this is set (fit-rheology --keep-static).
  bool keep_static = false;
};

// Collects and cleans the rows of the given runs (each needs J, mu, phi). `names` labels the runs (same
// length as `profiles`, or empty for "run <k>").
FitData collect(const std::vector<rheology::Profile>& profiles, const std::vector<std::string>& names = {},
                const CollectOptions& options = {});

}  // namespace rheobed::fits
