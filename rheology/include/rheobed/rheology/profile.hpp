// Profile: one depth-resolved rheology profile, the exchange format between all parts of rheobed
// (DESIGN.md §3). Columns are 1-D float64 arrays over y (ascending), each with a unit; scalars summarise
// the run (h_p_m, dpdx_pa_m, ...); provenance records how the profile was made.
//
// Files: HDF5 (group /profile, one dataset per column with a `unit` attribute; root attributes for
// `schema_version`, the scalars and the provenance), CSV (metadata as `#` lines, then a header and the
// rows) and a JSON summary (the scalars). See profile_io.hpp.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "rheobed/base/error.hpp"
#include "rheobed/base/provenance.hpp"

namespace rheobed::rheology {

inline constexpr int kProfileSchemaVersion = 1;

// The named columns of the format and their units. The first eleven are required of a full profile.
struct ColumnSpec {
  std::string_view name;
  std::string_view unit;
  bool required;
};
inline constexpr ColumnSpec kProfileColumns[] = {
    {"y_m", "m", true},
    {"phi", "1", true},
    {"u_p_m_s", "m/s", true},
    {"u_f_m_s", "m/s", true},
    {"gamma_dot_1_s", "1/s", true},
    {"tau_pa", "Pa", true},
    {"p_p_pa", "Pa", true},
    {"J", "1", true},
    {"mu", "1", true},
    {"eta_s", "1", true},
    {"eta_n", "1", true},
    {"tau_hydro_pa", "Pa", false},
    {"tau_contact_pa", "Pa", false},
    {"phi_std", "1", false},
    {"u_p_std_m_s", "m/s", false},
    // Standard errors of the derived columns (image method: propagated from phi_std, u_p_std_m_s, h_p's
    // and u_p,in's errors; reconstruct/src/analysis.cpp build_profile).
    {"gamma_dot_std_1_s", "1/s", false},
    {"tau_std_pa", "Pa", false},
    {"p_p_std_pa", "Pa", false},
    {"J_std", "1", false},
    {"mu_std", "1", false},
    {"static_bed", "1", false},  // 1 where the bed is at rest (image method: below h_s); fits leave these out
};
// The unit of a named column, or nullopt for a column the format does not name.
std::optional<std::string_view> standard_unit(std::string_view column);
// Names of the required columns, in format order.
std::vector<std::string> required_columns();

// Known summary scalars and their meaning (units in the names; P0l is a grey level, A_c dimensionless):
//   reconstruct: h_p_m, h_c_m, u_p_in_m_s, phi_in, q_f_m2_s, dpdx_pa_m, tau_f_hp_pa, P0l, y0_m, A_c
//   DNS:         h_p_m, t0, t1, sigma_ref_pa, ...
// Any other double-valued scalar is carried through unchanged.

// How the profile was made (program, version, configuration, input hashes, time): base/provenance.hpp.
using Provenance = base::Provenance;

struct Column {
  std::string name;
  std::string unit;
  std::vector<double> values;

  bool operator==(const Column&) const = default;
};

// Thrown by validation and I/O: names the file (or "<memory>"), the field and what was expected (an
// InputError: programs exit 2 with its one-line message).
class ProfileError : public base::InputError {
 public:
  using base::InputError::InputError;
};

class Profile {
 public:
  // Number of rows (0 for a profile without columns).
  std::size_t size() const { return columns_.empty() ? 0 : columns_.front().values.size(); }
  const std::vector<Column>& columns() const { return columns_; }
  bool has_column(std::string_view name) const;
  // The values of a column; ProfileError if absent.
  std::span<const double> column(std::string_view name) const;
  // Adds or replaces a column. The unit defaults to the standard unit (ProfileError for an unknown column
  // without a unit, or a standard column with another unit). Lengths are checked by validate().
  void set_column(std::string name, std::vector<double> values, std::optional<std::string> unit = {});

  std::map<std::string, double> scalars;
  Provenance provenance;

  bool operator==(const Profile&) const;

 private:
  std::vector<Column> columns_;  // in insertion order
};

struct ValidationOptions {
  // Columns that must be present; the full Profile by default. fit-rheology asks only for J, mu, phi.
  std::vector<std::string> required = required_columns();
  // y_m, when present, must be strictly increasing (false lets fit-rheology accept unsorted rows).
  bool require_increasing_y = true;
};

// Checks required columns, equal lengths, standard units, and y_m finite and strictly increasing.
// Throws ProfileError naming `source` (the file, or "<memory>") and the offending field.
void validate(const Profile& profile, const std::string& source, const ValidationOptions& options = {});

}  // namespace rheobed::rheology
