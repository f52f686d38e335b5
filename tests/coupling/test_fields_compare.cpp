// basalt compare-fields: reading fields.csv, the model interpolated onto the reference's bins
// and times, relative L2 errors, fronts and rears.
#include <unistd.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "basalt/coupling/compare_fields_command.hpp"
#include "basalt/coupling/fields_compare.hpp"

using namespace basalt::coupling;
namespace fs = std::filesystem;

namespace {

fs::path dir(const std::string& n) {
  const fs::path p = fs::temp_directory_path() / ("basalt_fields_compare_" + std::to_string(::getpid()) + "_" + n);
  fs::create_directories(p);
  return p;
}

// A block h = 4 over [x0(t), x0(t) + 10) moving at speed c, in bins of width dx, times 0..T.
void write_block(const fs::path& d, double dx, double c, double dt_out, int outputs, bool hold_up) {
  std::ofstream f(d / "fields.csv");
  f << "# a test block\nt,x_over_d,h_over_d,u_mean,flux" << (hold_up ? ",hold_up_over_d" : "") << "\n";
  for (int k = 0; k < outputs; ++k) {
    const double t = k * dt_out, x0 = 10 + c * t;
    for (double x = 0.5 * dx; x < 100; x += dx) {
      const bool in = x >= x0 && x < x0 + 10;
      f << t << "," << x << "," << (in ? 4.0 : 0.0) << "," << (in ? c : 0.0) << "," << (in ? 4 * c : 0.0);
      if (hold_up) f << "," << (in ? 2.4 : 0.0);
      f << "\n";
    }
  }
}

}  // namespace

TEST(FieldsCompare, IdenticalFieldsHaveNoError) {
  const fs::path a = dir("a"), out = dir("out_same");
  write_block(a, 2.0, 1.0, 5.0, 5, true);
  const FieldsSeries s = read_fields_csv(a / "fields.csv");
  ASSERT_EQ(s.t.size(), 5u);
  ASSERT_EQ(s.x[0].size(), 50u);
  for (std::size_t k = 0; k < s.t.size(); ++k) {
    const FieldsErrors e = compare_at(s, k, s, 0.5);
    EXPECT_EQ(e.h_l2, 0.0);
    EXPECT_EQ(e.u_l2, 0.0);
    EXPECT_NEAR(e.front_ref, 20 + 5.0 * static_cast<double>(k), 2.0);  // within a bin of the block's end
    EXPECT_DOUBLE_EQ(e.front_model, e.front_ref);
    EXPECT_DOUBLE_EQ(e.rear_model, e.rear_ref);
  }
  EXPECT_EQ(compare_fields_command(a, a, out, 0.5), 0);
  EXPECT_TRUE(fs::exists(out / "errors.csv") && fs::exists(out / "errors.md"));
  std::ifstream md(out / "errors.md");
  const std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("| front, error / travel | 0.000 |"), std::string::npos) << text;  // 20 d of travel: counted
  fs::remove_all(a);
  fs::remove_all(out);
}

// A model on a finer mesh and at other times, of a block moving at another speed: the error of
// h is that of two boxes of height 4 and length 10 displaced by (c_m - c_r) t, i.e.
// sqrt(2 |shift| / 10) while the shift is under 10; the front error per travel is (c_m - c_r)/c_r.
TEST(FieldsCompare, AShiftedBlockHasTheErrorOfItsShift) {
  const fs::path r = dir("ref"), m = dir("model");
  write_block(r, 2.0, 1.0, 4.0, 3, true);       // t = 0, 4, 8
  write_block(m, 0.5, 1.5, 2.0, 5, false);      // t = 0, 2, .. 8 on bins of 0.5 d
  const FieldsSeries ref = read_fields_csv(r / "fields.csv"), mod = read_fields_csv(m / "fields.csv");
  const FieldsErrors e0 = compare_at(ref, 0, mod, 0.5);
  EXPECT_NEAR(e0.h_l2, 0.0, 1e-12);
  const FieldsErrors e = compare_at(ref, 2, mod, 0.5);  // t = 8: shift 4 d
  EXPECT_NEAR(e.h_l2, std::sqrt(2 * 4.0 / 10), 0.06);  // up to the interpolation of the edges
  EXPECT_NEAR(e.front_ref, 28, 1e-9);
  EXPECT_NEAR(e.front_model, 32, 1.0);  // the model's edge on the reference's 2 d bins
  fs::remove_all(r);
  fs::remove_all(m);
}

// A steady chute: the model's last output against the DEM's fields_mean.csv. A model whose
// last state is the mean scaled by 1.1 in h and 0.8 in u has relative L2 errors of 0.1 and 0.2;
// its earlier outputs do not count.
TEST(FieldsCompare, ASteadyChuteIsComparedOnTheModelsLastOutput) {
  const fs::path r = dir("steady_ref"), m = dir("steady_model"), out = dir("steady_out");
  const auto h = [](double x) { return 6.0 + 2.0 * std::sin(2 * M_PI * x / 100); };
  const auto u = [](double x) { return 3.0 - std::cos(2 * M_PI * x / 100); };
  {
    std::ofstream f(r / "fields_mean.csv");
    f << "# steady mean\nx_over_d,h_over_d,h_err,u_mean,u_err,flux,flux_err,hold_up_over_d,hold_up_err\n";
    for (double x = 1; x < 100; x += 2) f << x << "," << h(x) << ",0.01," << u(x) << ",0.01," << h(x) * u(x) << ",0.1,3.6,0.01\n";
    std::ofstream g(r / "fields.csv");  // the transient: only its times are compared, not checked here
    g << "t,x_over_d,h_over_d,u_mean,flux,hold_up_over_d\n";
    for (double x = 1; x < 100; x += 2) g << "0," << x << ",8,0,0,4.8\n";
  }
  {
    std::ofstream f(m / "fields.csv");
    f << "t,x_over_d,h_over_d,u_mean,flux\n";
    for (double x = 0.25; x < 100; x += 0.5) f << "0," << x << ",8,0,0\n";  // the start: not compared
    for (double x = 0.25; x < 100; x += 0.5)
      f << "50," << x << "," << 1.1 * h(x) << "," << 0.8 * u(x) << "," << 0.88 * h(x) * u(x) << "\n";
  }
  EXPECT_EQ(compare_fields_command(r, m, out, 0.5), 0);
  ASSERT_TRUE(fs::exists(out / "steady.csv"));
  std::ifstream md(out / "errors.md");
  const std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("| h (d) | 0.100 |"), std::string::npos) << text;
  EXPECT_NE(text.find("| u (sqrt(g d)) | 0.200 |"), std::string::npos) << text;
  // the reference never moves its front: no front error is reported, rather than a 0 that was never measured
  EXPECT_NE(text.find("| front, error / travel | – (the reference front never travelled 5 bins) |"), std::string::npos)
      << text;
  fs::remove_all(r);
  fs::remove_all(m);
  fs::remove_all(out);
}

TEST(FieldsCompare, MalformedFilesAreRefusedNamingFileAndLine) {
  const fs::path a = dir("bad");
  {
    std::ofstream f(a / "fields.csv");
    f << "t,x_over_d,h_over_d,u_mean,flux\n0,1,2,3,4\n0,0.5,2,3,4\n";
  }
  try {
    read_fields_csv(a / "fields.csv");
    FAIL() << "bins out of order accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("fields.csv:3"), std::string::npos) << e.what();
  }
  {
    std::ofstream f(a / "fields.csv");
    f << "t,x_over_d,h_over_d,u_mean,flux\n0,1,nan,3,4\n";
  }
  EXPECT_THROW(read_fields_csv(a / "fields.csv"), std::runtime_error);
  {
    std::ofstream f(a / "fields.csv");
    f << "t,x,h\n0,1,2\n";
  }
  EXPECT_THROW(read_fields_csv(a / "fields.csv"), std::runtime_error);
  fs::remove_all(a);
}

// The friction a steady periodic layer implies: tan(theta) on a uniform layer; on a layer of one
// flux q whose depth varies, tan th - [alpha q^2 (1/h)_x + K cos th h h_x]/(h cos th), converging
// at second order.
TEST(ImpliedBasalFriction, UniformLayerAndASmoothVaryingOne) {
  const double theta = 25, c = std::cos(theta * M_PI / 180), alpha = 1.25, K = 1.0, L = 100, q = 30;
  const std::vector<double> flat(10, 8.0), u(10, 3.0);
  for (double mu : implied_basal_friction(flat, flat, u, 1.0, theta, alpha, K))
    EXPECT_NEAR(mu, std::tan(theta * M_PI / 180), 1e-15);
  std::vector<double> err;
  for (int n : {50, 100, 200}) {
    const double dx = L / n;
    std::vector<double> h, v, exact;
    for (int i = 0; i < n; ++i) {
      const double x = (i + 0.5) * dx, k = 2 * M_PI / L;
      const double hi = 8 + std::sin(k * x), hx = k * std::cos(k * x);
      h.push_back(hi);
      v.push_back(q / hi);
      exact.push_back(std::tan(theta * M_PI / 180) - (-alpha * q * q * hx / (hi * hi) + K * c * hi * hx) / (hi * c));
    }
    const auto mu = implied_basal_friction(h, h, v, dx, theta, alpha, K);
    double e = 0;
    for (int i = 0; i < n; ++i) e = std::max(e, std::abs(mu[i] - exact[i]));
    err.push_back(e);
  }
  EXPECT_LT(err[2], 1e-3);
  EXPECT_GT(std::log2(err[1] / err[2]), 1.9);
}

// A steady layer of uniform hold-up on two stretches whose bases resist by tan(theta) +- 0.05:
// the longitudinal contact stress carries the difference from the weak stretch to the strong
// one, the balance closes to round-off, each stretch's friction is its own, K is S over S_hyd.
TEST(StretchBalance, LongitudinalStressCarriesOneStretchsSurplusToTheOther) {
  const double theta = 25, t = theta * M_PI / 180, M = 5, dx = 2;
  StressMeans s;
  double S = 20;
  for (int k = 0; k < 10; ++k) {
    const double mu = std::tan(t) + (k < 5 ? 0.05 : -0.05);
    s.x.push_back((k + 0.5) * dx);
    s.sigma_b.push_back(M * std::cos(t));
    s.tau_b.push_back(-mu * M * std::cos(t));
    s.tau_b_err.push_back(0.01);
    s.S_face.push_back(S);
    s.momentum_flux.push_back(3.0);
    s.S_hydrostatic.push_back(10.0);
    S += (M * std::sin(t) - mu * M * std::cos(t)) * dx;  // the next face
  }
  EXPECT_NEAR(S, 20, 1e-12);  // periodic
  const std::vector<double> hold_up(10, M);
  const StretchBalance a = stretch_balance(s, hold_up, dx, theta, 0, 10), b = stretch_balance(s, hold_up, dx, theta, 10, 20);
  EXPECT_EQ(a.bins, 5);
  EXPECT_NEAR(a.mu_b, std::tan(t) + 0.05, 1e-14);
  EXPECT_NEAR(b.mu_b, std::tan(t) - 0.05, 1e-14);
  EXPECT_NEAR(a.mu_b_err, std::sqrt(5.0) * 0.01 / (5 * M * std::cos(t)), 1e-15);
  EXPECT_NEAR(a.gravity, 5 * M * std::sin(t) * dx, 1e-12);
  EXPECT_NEAR(a.contact_in, 5 * 0.05 * M * std::cos(t) * dx, 1e-12);  // pushed in from the weak stretch
  EXPECT_NEAR(b.contact_in, -a.contact_in, 1e-12);
  EXPECT_NEAR(a.momentum_in, 0, 1e-14);
  EXPECT_NEAR(a.residual, 0, 1e-12);
  EXPECT_NEAR(b.residual, 0, 1e-12);
  EXPECT_NEAR(a.K_a, 2.0, 1e-14);
  EXPECT_NEAR(b.K_a, s.S_face[5] / 10.0, 1e-14);
  EXPECT_THROW(stretch_balance(s, hold_up, dx, theta, 40, 50), std::invalid_argument);
  EXPECT_THROW(stretch_balance(s, std::vector<double>(9, M), dx, theta, 0, 10), std::invalid_argument);
}

TEST(StretchBalance, StressFileIsReadOrRefusedNamingTheProblem) {
  const fs::path dir = fs::temp_directory_path() / ("stress_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string header = "# a comment\nx_over_d,tau_b,tau_b_err,sigma_b,sigma_b_err,mu_b,mu_b_err,S_face,S_face_err,"
                             "momentum_flux,momentum_flux_err,S_hydrostatic,S_hydrostatic_err\n";
  std::ofstream(dir / "ok.csv") << header << "1,-2,0.1,4,0.1,0.5,0.01,9,0.2,3,0.1,8,0.1\n3,-2,0.1,4,0.1,0.5,0.01,9,0.2,3,0.1,8,0.1\n";
  const StressMeans s = read_fields_stress_mean(dir / "ok.csv");
  ASSERT_EQ(s.x.size(), 2u);
  EXPECT_EQ(s.tau_b[1], -2);
  EXPECT_EQ(s.S_hydrostatic[0], 8);
  std::ofstream(dir / "nan.csv") << header << "1,-2,0.1,4,0.1,0.5,0.01,nan,0.2,3,0.1,8,0.1\n3,-2,0.1,4,0.1,0.5,0.01,9,0.2,3,0.1,8,0.1\n";
  std::ofstream(dir / "nocol.csv") << "x_over_d,tau_b\n1,2\n3,4\n";
  for (const auto& [f, what] : {std::pair{"nan.csv", "S_face = nan is not finite"}, std::pair{"nocol.csv", "no column tau_b_err"}}) {
    try {
      read_fields_stress_mean(dir / f);
      ADD_FAILURE() << f << " was read";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  }
  fs::remove_all(dir);
}
