// Accuracy of the image method against the exact truth of rendered frames (render.hpp): the issue's
// measures, on the analysis's own bins.
//   h_p error in d_p; phi RMS error in d_p/2 bins over [h_c - 2 d_p, h_p]; u_p RMS error over [h_c, h_p]
//   relative to the truth u_p,in; G against the truth-profile value (the same reconstruction applied to the
//   truth phi and u_p on bins centred on the true h_p).
// For a frictional bed (render.hpp frictional_bed) also the physical truth of the bed flow: its particles'
// u_p,in, its fluid's u_f(h_p) and its pressure gradient G, against which the image method's bias includes
// what no image shows (the top beads' centres move slower than the particles' continuum at h_p, and the
// fluid there slips past them).
// Truth per bin: phi = mean of the rows' noise-free area fractions, u_p = area-weighted mean velocity.
#pragma once

#include <filesystem>

#include "rheobed/reconstruct/analysis.hpp"
#include "rheobed/reconstruct/render.hpp"

namespace rheobed::reconstruct {

// truth.csv and truth.json of a rendered run directory (only the fields the comparison needs).
Truth read_truth(const std::filesystem::path& dir);

struct TruthComparison {
  double h_p_error_d_p = 0;  // (estimate - truth) / d_p
  double phi_rms = 0;        // over the bins in [h_c - 2 d_p, h_p]
  int phi_bins = 0;
  double u_p_rms_rel = 0;  // RMS (u_p - truth) / truth u_p,in over the bins in [h_c, h_p]
  int u_p_bins = 0;
  double G = 0, G_truth = 0;    // [Pa/m]; G_truth: the experiment's fluid model on the truth profile
  double G_rel_error = 0;       // (G - G_truth) / |G_truth|
  double G_stderr_rel = 0;      // the reported standard error of G from h_p's, relative
  double u_p_in_truth = 0;      // truth-profile value at h_p [m/s]
  double u_p_in = 0;            // the estimate [m/s]
  double u_p_in_rel_error = 0;  // (estimate - truth-profile value) / truth-profile value
  // The bed flow's (NaN without one): G, u_p,in and the estimate's relative errors against them.
  double G_model = 0, u_p_in_model = 0, G_model_rel_error = 0, u_p_in_model_rel_error = 0;
  // The reconstructed fluid's velocity at h_p (u_p,in for the paper's fluid) and its error against the bed
  // flow's fluid there (NaN without a bed flow).
  double u_f_in = 0, u_f_in_model_rel_error = 0;
};

TruthComparison compare_with_truth(const Experiment& experiment, const ImageAnalysis& analysis,
                                   const rheology::Profile& profile, const Truth& truth);

}  // namespace rheobed::reconstruct
