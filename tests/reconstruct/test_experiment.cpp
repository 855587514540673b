// experiment.toml: parsing, defaults, round trip and every kind of bad input (one error naming the field).
#include <gtest/gtest.h>

#include <string>

#include "rheobed/reconstruct/experiment.hpp"

namespace rr = rheobed::reconstruct;

namespace {

const std::string kMinimal = R"(
[camera]
mm_per_pixel = 0.029
frame_interval_s = 0.05
y_zero_row = 2241.0
[channel]
height_m = 0.065
width_m = 0.035
[fluid]
viscosity_pa_s = 0.39
density_kg_m3 = 1100
flow_rate_m3_s = 2.7e-6
[particles]
diameter_m = 1.1e-3
density_kg_m3 = 2310
phi_c = 0.585
)";

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return text.replace(pos, from.size(), to);
}

// Parses and returns the error's field (empty when parsing succeeds).
std::string error_field(const std::string& text) {
  try {
    rr::parse_experiment(text, "exp.toml");
  } catch (const rr::ExperimentError& e) {
    EXPECT_EQ(e.file(), "exp.toml");
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line: " << e.what();
    return e.field();
  }
  return "";
}

}  // namespace

TEST(Experiment, ParsesTheDesignExampleWithDefaults) {
  const rr::Experiment e = rr::parse_experiment(kMinimal, "exp.toml");
  EXPECT_DOUBLE_EQ(e.mm_per_pixel, 0.029);
  EXPECT_DOUBLE_EQ(e.y_zero_row, 2241.0);
  EXPECT_DOUBLE_EQ(e.fluid_density_kg_m3, 1100.0);  // an integer converts
  EXPECT_EQ(e.processing.frames_per_average, 10);
  EXPECT_EQ(e.processing.piv_mode, rr::PivMode::kEnsemble);
  EXPECT_FALSE(e.velocity_profile.has_value());
  // y(row): row y_zero_row is y = 0, rows above it have y > 0.
  EXPECT_DOUBLE_EQ(e.y_of_row(2241.0), 0.0);
  EXPECT_NEAR(e.y_of_row(2241.0 - 1000.0), 0.029, 1e-15);
  EXPECT_NEAR(e.row_of_y(e.y_of_row(17.25)), 17.25, 1e-9);
  EXPECT_NEAR(e.d_p_px(), 1.1 / 0.029, 1e-12);
}

TEST(Experiment, TomlRoundTripKeepsEveryValue) {
  rr::Experiment e = rr::parse_experiment(kMinimal, "exp.toml");
  e.processing.roi_columns = std::array<int, 2>{4, 300};
  e.processing.piv_mode = rr::PivMode::kInstantaneous;
  e.processing.bed_height_m = 0.05;
  e.processing.frames_per_average = 7;
  e.velocity_profile = "fluid.csv";
  const rr::Experiment back = rr::parse_experiment(rr::to_toml(e), "back.toml");
  EXPECT_EQ(rr::to_toml(back), rr::to_toml(e));
  EXPECT_EQ(back.processing.roi_columns->at(1), 300);
  EXPECT_EQ(*back.velocity_profile, "fluid.csv");
}

TEST(Experiment, BadInputNamesTheField) {
  EXPECT_EQ(error_field(replace(kMinimal, "viscosity_pa_s = 0.39", "viscosity_pa_s = -0.39")),
            "fluid.viscosity_pa_s");
  EXPECT_EQ(error_field(replace(kMinimal, "phi_c = 0.585", "phi_c = 1.0")), "particles.phi_c");
  EXPECT_EQ(error_field(replace(kMinimal, "phi_c = 0.585", "phi_c = 1.2")), "particles.phi_c");
  EXPECT_EQ(error_field(replace(kMinimal, "mm_per_pixel = 0.029\n", "")), "camera.mm_per_pixel");
  EXPECT_EQ(error_field(replace(kMinimal, "mm_per_pixel", "mm_per_pixl")), "camera.mm_per_pixl");
  EXPECT_EQ(error_field(kMinimal + "[procesing]\nframes_per_average = 4\n"), "procesing");
  EXPECT_EQ(error_field(kMinimal + "[processing]\nframes_per_average = 1\n"),
            "processing.frames_per_average");
  EXPECT_EQ(error_field(kMinimal + "[processing]\npiv_mode = \"fast\"\n"), "processing.piv_mode");
  EXPECT_EQ(error_field(kMinimal + "[processing]\nroi_columns = [10, 5]\n"), "processing.roi_columns");
  EXPECT_EQ(error_field(replace(kMinimal, "density_kg_m3 = 2310", "density_kg_m3 = 1000")),
            "particles.density_kg_m3");
  EXPECT_EQ(error_field(replace(kMinimal, "height_m = 0.065", "height_m = \"tall\"")), "channel.height_m");
  EXPECT_EQ(error_field(replace(kMinimal, "[channel]\nheight_m = 0.065\nwidth_m = 0.035\n", "")), "channel");
  EXPECT_EQ(error_field("[camera\n"), "");  // a syntax error names no field ...
  EXPECT_THROW(rr::parse_experiment("[camera\n", "exp.toml"), rr::ExperimentError);  // ... but is an error
  try {
    rr::parse_experiment(replace(kMinimal, "mm_per_pixel", "mm_per_pixl"), "exp.toml");
  } catch (const rr::ExperimentError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'mm_per_pixel'"), std::string::npos) << e.what();
  }
}
