// Crash-safe writes, output-path checks, the HDF5 wrapper, the particle-snapshot schema and the series
// and XDMF writers (base/). Truth: files written and read back, and the operating system's own answers
// (a dead process, a file-size limit).
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "rheobed/base/atomic_file.hpp"
#include "rheobed/base/error.hpp"
#include "rheobed/base/h5.hpp"
#include "rheobed/base/least_squares.hpp"
#include "rheobed/base/particle_snapshot.hpp"
#include "rheobed/base/paths.hpp"
#include "rheobed/base/text_file.hpp"
#include "rheobed/base/time_series.hpp"
#include "rheobed/base/xdmf.hpp"

namespace fs = std::filesystem;
namespace base = rheobed::base;
namespace h5 = rheobed::base::h5;

namespace {

struct Scratch {
  fs::path dir;
  Scratch() {
    dir = fs::temp_directory_path() / ("rheobed_base_" + std::to_string(::getpid()) + "_" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~Scratch() { fs::remove_all(dir); }
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int temporaries(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir))
    n += e.path().filename().string().find(".tmp-") != std::string::npos;
  return n;
}

base::ParticleRecords three_particles() {
  base::ParticleRecords p;
  p.resize(3);
  for (std::size_t i = 0; i < 3; ++i) {
    p.id[i] = static_cast<std::int64_t>(10 + i);
    p.fixed[i] = i == 0;
    p.radius[i] = 5e-4 * (1 + 0.1 * static_cast<double>(i));
    p.density[i] = 2500;
    p.x[i] = {1e-3 * static_cast<double>(i), 2e-3, 1.0 / 3.0};
    p.u[i] = {0.1, -0.2, 0.3 * static_cast<double>(i)};
    p.f_contact_normal[i] = {0, 1e-6, 0};
  }
  return p;
}

}  // namespace

TEST(AtomicFile, AFailedWriteLeavesThePreviousFileAndNoTemporary) {
  Scratch s;
  const fs::path target = s.dir / "a.txt";
  base::write_text_atomically(target, "first\n");
  EXPECT_EQ(slurp(target), "first\n");
  EXPECT_THROW(base::write_atomically(target,
                                      [](const fs::path& tmp) {
                                        std::ofstream(tmp) << "half";
                                        throw std::runtime_error("disk gone");
                                      }),
               std::runtime_error);
  EXPECT_EQ(slurp(target), "first\n");
  EXPECT_EQ(temporaries(s.dir), 0);
  // No directory, or a regular file in the way: an OutputError naming the target (exit 2).
  EXPECT_THROW(base::write_text_atomically(s.dir / "none" / "b.txt", "x"), base::OutputError);
  EXPECT_THROW(base::write_text_atomically(target / "c.txt", "x"), base::OutputError);
  EXPECT_THROW(base::create_output_directory(target / "sub"), base::OutputError);
}

// A full file system, as a file-size limit (RLIMIT_FSIZE: works unprivileged): the write fails with an
// OutputError and the previous file is still whole. In a child process, so the limit stays there.
TEST(AtomicFile, AFullDiskIsAnOutputErrorAndKeepsThePreviousFile) {
  Scratch s;
  const fs::path target = s.dir / "checkpoint.h5";
  base::write_hdf5_atomically(target,
                              [](hid_t f) { h5::write_vector(f, "x", std::vector<double>(10, 1.0), "m"); });
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::signal(SIGXFSZ, SIG_IGN);  // write() then fails with EFBIG instead of killing the process
    rlimit limit{64 * 1024, 64 * 1024};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    int code = 3;
    try {
      base::write_hdf5_atomically(
          target, [](hid_t f) { h5::write_vector(f, "x", std::vector<double>(1 << 20, 2.0)); });
      code = 4;  // it should not have fitted
    } catch (const base::OutputError&) {
      code = temporaries(target.parent_path()) == 0 ? 0 : 5;
    } catch (...) {
      code = 6;
    }
    ::_exit(code);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0)
      << "3: no error, 4: wrote past the limit, 5: temporary left, 6: other error";
  h5::QuietErrors quiet;
  h5::Handle f = h5::open_file_readonly(target);  // the previous checkpoint is intact
  EXPECT_EQ(h5::read_vector(f, "x"), std::vector<double>(10, 1.0));
}

TEST(AtomicFile, StaleTemporariesOfDeadProcessesAreRemoved) {
  Scratch s;
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);  // a pid that no longer runs
  const fs::path dead = s.dir / (".checkpoint.h5.tmp-" + std::to_string(child) + "-0");
  const fs::path alive = s.dir / (".series.h5.tmp-" + std::to_string(::getpid()) + "-3");
  std::ofstream(dead) << "x";
  std::ofstream(alive) << "x";
  std::ofstream(s.dir / "snap.h5") << "x";
  EXPECT_EQ(base::remove_stale_temporaries(s.dir), 1);  // mutation: skipping the kill(pid, 0) test removes 2
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(alive));
  EXPECT_TRUE(fs::exists(s.dir / "snap.h5"));
}

// read_text_file returns the bytes as written (a NUL, CR LF, no final newline) and names the file and its
// role in every failure. (Unreadable by permission is not tested: the tests run as root, who reads anyway.)
TEST(TextFile, ReadsTheBytesAndNamesEveryFailure) {
  Scratch s;
  const std::string bytes = std::string("a = 1\r\nb = \"x\"") + '\0' + "tail";
  {
    std::ofstream out(s.dir / "f.toml", std::ios::binary);
    out << bytes;
  }
  EXPECT_EQ(base::read_text_file(s.dir / "f.toml", "a scene"), bytes);
  { std::ofstream out(s.dir / "empty.toml"); }
  EXPECT_EQ(base::read_text_file(s.dir / "empty.toml", "a scene"), "");
  auto message = [&](const fs::path& p) {
    try {
      base::read_text_file(p, "a scene file (TOML)");
    } catch (const base::InputError& e) {
      EXPECT_EQ(e.file(), p.string());
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // Mutation tried: the directory test left out: a directory opens and reads as empty, and this fails.
  EXPECT_EQ(message(s.dir / "missing.toml"),
            (s.dir / "missing.toml").string() + ": expected a scene file (TOML) (no such file)");
  EXPECT_EQ(message(s.dir), s.dir.string() + ": expected a scene file (TOML) (not a regular file)");
}

TEST(Paths, OutputsThatWouldDestroyInputsAreRefused) {
  Scratch s;
  const fs::path in = s.dir / "in.csv";
  std::ofstream(in) << "J,mu,phi\n";
  fs::create_symlink(in, s.dir / "link.csv");
  auto refused = [&](const std::vector<base::OutputPath>& out) {
    try {
      base::check_outputs(out, {in});
    } catch (const base::OutputError& e) {
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
      return true;
    }
    return false;
  };
  EXPECT_TRUE(refused({{"--out", in}}));
  EXPECT_TRUE(refused({{"--out", s.dir / "." / "in.csv"}}));                         // another spelling
  EXPECT_TRUE(refused({{"--out", s.dir / "link.csv"}}));                             // a link to it
  EXPECT_TRUE(refused({{"--out", s.dir / "a.json"}, {"--csv", s.dir / "a.json"}}));  // two outputs, one file
  EXPECT_TRUE(refused({{"--out", in / "x.h5"}}));                                    // under a regular file
  EXPECT_TRUE(refused({{"--out", s.dir}}));                                          // a directory for a file
  EXPECT_TRUE(refused({{"--out", s.dir, true, true}}));    // clearing a directory that holds it
  EXPECT_FALSE(refused({{"--out", s.dir, true, false}}));  // writing beside it is fine
  EXPECT_FALSE(refused({{"--out", s.dir / "new" / "deep" / "out.h5"}, {"--csv", {}}}));
}

TEST(H5, TypedDatasetsAndAttributesRoundTrip) {
  Scratch s;
  const fs::path path = s.dir / "t.h5";
  base::write_hdf5_atomically(path, [](hid_t f) {
    const std::vector<std::int64_t> ids = {-1, 7, 1LL << 40};
    h5::write_dataset(f, "ids", {3}, ids.data(), "1");
    h5::Handle g = h5::create_group(f, "g");
    const std::vector<double> m = {1, 2, 3, 4, 5, 6};
    h5::write_dataset(g, "m", {2, 3}, m.data(), "m/s");
    h5::write_attribute(f, "n", 42LL);
    h5::write_attribute(f, "v", std::vector<double>{0.5, 0.25});
    h5::write_attribute(f, "s", std::string("text"));
    // Longer than the object header's 64 KB (the input hashes of ~700 frames): variable-length. Mutation
    // tried: without the variable-length branch the write throws "cannot create attribute long".
    std::string long_text;
    for (int i = 0; i < 3000; ++i)
      long_text += "frames/frame_" + std::to_string(i) + ".tif: sha256:0123456789;";
    h5::write_attribute(f, "long", long_text);
  });
  h5::QuietErrors quiet;
  EXPECT_TRUE(h5::is_hdf5(path));
  EXPECT_FALSE(h5::is_hdf5(s.dir / "absent.h5"));
  h5::Handle f = h5::open_file_readonly(path);
  EXPECT_TRUE(h5::exists(f, "/g/m"));
  EXPECT_FALSE(h5::exists(f, "/h/m"));  // a missing intermediate group is no error
  EXPECT_EQ(h5::read_dataset<std::int64_t>(f, "ids")[2], 1LL << 40);
  std::vector<hsize_t> dims;
  EXPECT_EQ(h5::read_dataset<double>(f, "g/m", &dims)[4], 5.0);
  EXPECT_EQ(dims, (std::vector<hsize_t>{2, 3}));
  EXPECT_EQ(h5::read_string_attribute(f, "g/m", "unit"), "m/s");
  EXPECT_EQ(h5::read_int_attribute(f, "n"), 42);
  EXPECT_EQ(h5::read_double_attributes(f, "v"), (std::vector<double>{0.5, 0.25}));
  EXPECT_EQ(h5::read_string_attribute(f, "s"), "text");
  const std::string long_text = h5::read_string_attribute(f, "long");
  EXPECT_GT(long_text.size(), 65536u);
  EXPECT_EQ(long_text.substr(0, 37), "frames/frame_0.tif: sha256:0123456789");
  EXPECT_THROW(h5::read_int_attribute(f, "s"), h5::Error);
  EXPECT_THROW(h5::read_vector(f, "g/m"), h5::Error);  // 2-D
  EXPECT_THROW(h5::read_vector(f, "nothing"), h5::Error);
}

TEST(ParticleSnapshot, RoundTripIsBitExactAndEveryDefectIsNamed) {
  Scratch s;
  base::SnapshotHeader h;
  h.time_s = 0.125;
  h.step = 40;
  h.domain_m = {1e-2, 3e-2, 5e-3};
  h.cells = {8, 24, 4};
  h.fluid_viscosity = 1e-3;
  h.provenance = "test";
  const base::ParticleRecords p = three_particles();
  const fs::path path = s.dir / "snap.h5";
  base::write_particle_snapshot(path, h, p);
  const base::ParticleSnapshot back = base::read_particle_snapshot(path);
  EXPECT_EQ(back.header.step, 40);
  EXPECT_EQ(back.header.domain_m, h.domain_m);
  EXPECT_EQ(back.header.cells, h.cells);
  EXPECT_EQ(back.header.provenance, "test");
  EXPECT_EQ(back.particles.id, p.id);
  EXPECT_EQ(back.particles.fixed, p.fixed);
  EXPECT_EQ(back.particles.x, p.x);
  EXPECT_EQ(back.particles.u, p.u);
  EXPECT_EQ(back.particles.f_contact_normal, p.f_contact_normal);
  // Every column of the schema is in the file with its unit.
  {
    h5::QuietErrors quiet;
    h5::Handle f = h5::open_file_readonly(path);
    for (const base::ParticleColumn& c : base::kParticleColumns)
      EXPECT_EQ(h5::read_string_attribute(f, "/particles/" + std::string(c.name), "unit"),
                std::string(c.unit));
  }
  auto field_of = [&](const std::function<void(hid_t)>& damage) {
    const fs::path bad = s.dir / "bad.h5";
    fs::copy_file(path, bad, fs::copy_options::overwrite_existing);
    {
      h5::QuietErrors quiet;
      h5::Handle f = h5::open_file_readwrite(bad);
      damage(f);
    }
    try {
      base::read_particle_snapshot(bad);
    } catch (const base::InputError& e) {
      EXPECT_EQ(e.file(), bad.string());
      return e.field();
    }
    return std::string("(read)");
  };
  EXPECT_EQ(field_of([](hid_t f) { H5Ldelete(f, "/particles/omega", H5P_DEFAULT); }), "/particles/omega");
  EXPECT_EQ(field_of([](hid_t f) { H5Adelete(f, "schema_version"); }), "schema_version");
  EXPECT_EQ(field_of([](hid_t f) {
              H5Adelete(f, "schema_version");
              h5::write_attribute(f, "schema_version", 99LL);
            }),
            "schema_version");
  EXPECT_EQ(field_of([](hid_t f) {
              H5Ldelete(f, "/particles/radius", H5P_DEFAULT);
              h5::Handle g = h5::open_group(f, "particles");
              const std::vector<double> r = {1e-3, 1e-3};  // 2 rows for 3 particles
              h5::write_dataset(g, "radius", {2}, r.data(), "m");
            }),
            "/particles/radius");
  EXPECT_EQ(field_of([](hid_t f) {
              H5Ldelete(f, "/particles/u", H5P_DEFAULT);
              h5::Handle g = h5::open_group(f, "particles");
              std::vector<double> u(9, 0.0);
              u[4] = std::numeric_limits<double>::quiet_NaN();
              h5::write_dataset(g, "u", {3, 3}, u.data(), "m/s");
            }),
            "/particles/u");
  EXPECT_EQ(field_of([](hid_t f) { H5Ldelete(f, "/particles", H5P_DEFAULT); }), "/particles");
  std::ofstream(s.dir / "junk.h5") << "not hdf5";
  EXPECT_THROW(base::read_particle_snapshot(s.dir / "junk.h5"), base::InputError);
}

TEST(TimeSeries, StoreLoadAndWriteKeepRowsAndUnits) {
  Scratch s;
  base::TimeSeries series({{"step", "1"}, {"time_s", "s"}});
  series.append({0, 0.0});
  series.append({10, 0.5});
  EXPECT_THROW(series.append({1}), std::invalid_argument);
  series.write(s.dir / "series.h5", {{"scene", "x = 1"}});
  base::write_hdf5_atomically(s.dir / "cp.h5", [&](hid_t f) { series.store(f, "series"); });
  base::TimeSeries back({{"step", "1"}, {"time_s", "s"}});
  {
    h5::Handle f = h5::open_file_readonly(s.dir / "cp.h5");
    back.load(f, "series");
  }
  EXPECT_EQ(back.rows(), series.rows());
  h5::Handle f = h5::open_file_readonly(s.dir / "series.h5");
  EXPECT_EQ(h5::read_vector(f, "time_s"), (std::vector<double>{0.0, 0.5}));
  EXPECT_EQ(h5::read_string_attribute(f, "time_s", "unit"), "s");
  EXPECT_EQ(h5::read_int_attribute(f, "schema_version"), 1);
  base::TimeSeries wide({{"a", "1"}, {"b", "1"}, {"c", "1"}});
  h5::Handle cp = h5::open_file_readonly(s.dir / "cp.h5");
  EXPECT_THROW(wide.load(cp, "series"), h5::Error);  // another width
}

TEST(Xdmf, PointSeriesCarriesThePhysicalTimeAndEveryField) {
  const std::string x =
      base::xdmf::point_series("p", {{0, 0.0, "s0.h5", 3}, {100, 2.5e-3, "s100.h5", 3}}, "/particles/x",
                               {{"radius", "/particles/radius", 1, "Float"},
                                {"F_hydro", "/particles/F_hydro", 3, "Float"},
                                {"id", "/particles/id", 1, "Int"},
                                {"D_hydro", "/particles/D_hydro", 9, "Float"}});
  EXPECT_NE(x.find("<Time Value=\"0.0025\"/>"), std::string::npos) << x;  // seconds, not the step number
  EXPECT_NE(x.find("s100.h5:/particles/F_hydro"), std::string::npos);
  EXPECT_NE(x.find("AttributeType=\"Vector\""), std::string::npos);
  EXPECT_NE(x.find("NumberType=\"Int\""), std::string::npos);
  // A tensor (the coupled runs' D_hydro) is one attribute of 9 components, not a scalar of N x 9.
  EXPECT_NE(x.find("<Attribute Name=\"D_hydro\" AttributeType=\"Tensor\""), std::string::npos) << x;
  EXPECT_NE(x.find("Dimensions=\"3 9\""), std::string::npos) << x;
  const std::string g =
      base::xdmf::grid_series("f", {{5, 1.5, "a.h5", 0}}, {4, 8, 2}, 0.1, {{"u", "/fluid/u", 1, "Float"}});
  EXPECT_NE(g.find("Dimensions=\"3 9 5\""), std::string::npos) << g;
  EXPECT_NE(g.find("Dimensions=\"2 8 4\" NumberType=\"Float\""), std::string::npos) << g;
}

// Least squares against exact data (mutation: a wrong binomial in the back-conversion of polynomial_fit,
// or a dropped weight in weighted_line, breaks the exact recovery).
TEST(LeastSquares, ExactLinesAndPolynomialsAreRecovered) {
  const std::vector<double> x = {1e-2, 2e-2, 3.5e-2, 5e-2, 8e-2}, w = {1, 2, 0.5, 1, 3};
  std::vector<double> y, q;
  for (double v : x) y.push_back(0.7 - 4.0 * v), q.push_back(2.0 + 30.0 * v - 900.0 * v * v);
  const base::LineFit l = base::weighted_line(x, y, w);
  EXPECT_NEAR(l.intercept, 0.7, 1e-14);
  EXPECT_NEAR(l.slope, -4.0, 1e-12);
  double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    sw += 1, sx += x[i], sy += y[i], sxx += x[i] * x[i], sxy += x[i] * y[i];
  const base::LineFit s = base::line_from_sums(sw, sx, sy, sxx, sxy);
  EXPECT_NEAR(s.slope, -4.0, 1e-10);
  EXPECT_NEAR(s.intercept, 0.7, 1e-12);
  const std::vector<double> c = base::polynomial_fit(x, q, 2);
  EXPECT_NEAR(c[0], 2.0, 1e-11);
  EXPECT_NEAR(c[1], 30.0, 1e-9);
  EXPECT_NEAR(c[2], -900.0, 1e-7);
  // Noisy points: the least-squares line of (0,0), (1,1), (2,1) is 1/6 + x/2 (worked by hand).
  const std::vector<double> px = {0, 1, 2}, py = {0, 1, 1};
  const std::vector<double> p = base::polynomial_fit(px, py, 1);
  EXPECT_NEAR(p[0], 1.0 / 6.0, 1e-14);
  EXPECT_NEAR(p[1], 0.5, 1e-14);
  EXPECT_THROW(base::polynomial_fit(px, py, 3), std::invalid_argument);
}
