// XDMF 3 indices that make a series of HDF5 outputs open in ParaView (File > Open, the .xmf file): a
// temporal collection whose Time is the physical time of each output, on a uniform grid (cell-centred
// fields) or on points (particles), every attribute read from its HDF5 dataset.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace rheobed::base::xdmf {

struct Step {
  std::int64_t step = 0;
  double time_s = 0;
  std::string file;        // relative to the .xmf file
  std::size_t points = 0;  // point series: the number of points of this output
};

struct Field {
  std::string name;                   // as ParaView shows it
  std::string dataset;                // HDF5 path in the step's file, e.g. "/fluid/u"
  int components = 1;                 // 1 (scalar), 3 (vector) or 9 (tensor, row-major)
  std::string number_type = "Float";  // "Float" (float64), "Int" (int64) or "UChar" (uint8)
};

// Cells of a uniform grid (spacing λ, origin 0), datasets stored [N_z][N_y][N_x].
std::string grid_series(const std::string& name, const std::vector<Step>& steps,
                        const std::array<int, 3>& cells, double spacing_m,
                        const std::vector<Field>& cell_fields);
// Points at the N x 3 dataset `positions`, with node fields.
std::string point_series(const std::string& name, const std::vector<Step>& steps,
                         const std::string& positions, const std::vector<Field>& fields);

}  // namespace rheobed::base::xdmf
