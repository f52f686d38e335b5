// The vector contact laws (docs/dem-force-loop.md, "Vector contact laws") against the scalar reference:
// every level this CPU runs, contact by contact (forces, torques, the updated history, the
// energy channels) on contacts that stick and slide, of flow-flow and flow-base pairs, with zero
// overlap, a new (zero) history, a history along the normal and a separating contact whose
// force is clipped; batches of every length. The flow at every level: test_simd_flow.cpp.
// Levels this CPU or build lacks are reported as skipped.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "basalt/dem/simd.hpp"
#include "simd_levels.hpp"

using namespace basalt::dem;

namespace {

// One contact's inputs (the batch columns the laws read) and its history before the step.
struct ContactIn {
  double n[3], delta, R_star, m_star, vn, vt[3], ai;
  TangentialHistory h;
};

// A contact's results and a scale of each (the size of the terms that make it up), for the
// round-off comparison.
struct ContactOut {
  double fn, sqrt_Rd, sqrt_Sm, ft[3], torque[3], xi[3], k_t;
  double normal_damping, t_damping, t_sliding, t_stiffness, power;
};

constexpr double kDt = 1e-5;

// Contacts of a chute (d = 5 mm, v ~ 0.5 m/s) drawn at random, some of each kind and case.
std::vector<ContactIn> make_contacts(std::uint32_t count, const PairParams& p, bool base) {
  std::mt19937_64 rng(base ? 7 : 3);
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  const double R = 0.0025, Rb = 0.00125, m = 2650.0 * 4.0 / 3.0 * M_PI * R * R * R;
  std::vector<ContactIn> c(count);
  for (std::uint32_t q = 0; q < count; ++q) {
    ContactIn& x = c[q];
    double len = 0;
    do {
      for (double& v : x.n) v = u(rng);
      len = std::sqrt(x.n[0] * x.n[0] + x.n[1] * x.n[1] + x.n[2] * x.n[2]);
    } while (len < 0.1);
    for (double& v : x.n) v /= len;
    const double Ri = R * (1 + 0.1 * u(rng)), Rj = base ? Rb : R * (1 + 0.1 * u(rng));
    const double mi = m * std::pow(Ri / R, 3), mj = m * std::pow(Rj / R, 3);
    x.R_star = Ri * Rj / (Ri + Rj);
    x.m_star = base ? mi : mi * mj / (mi + mj);
    x.delta = 1e-3 * R * std::pow(u01(rng), 2) * 5;  // up to 0.5 % of R
    x.vn = 0.5 * u(rng);
    // tangential velocity in the tangent plane
    double w[3] = {u(rng), u(rng), u(rng)};
    const double wn = w[0] * x.n[0] + w[1] * x.n[1] + w[2] * x.n[2];
    const double sv = 0.3 * u01(rng);
    for (int k = 0; k < 3; ++k) x.vt[k] = sv * (w[k] - wn * x.n[k]);
    x.ai = Ri - 0.5 * x.delta;
    // history: a spring of up to ~2x the Coulomb limit, with a small normal part (the contact
    // rotated since the last step), and the k_t of the last step near the current one
    const double k_t = 8.0 * p.G_star * std::sqrt(x.R_star * x.delta);
    const double fn_el = 4.0 / 3.0 * p.E_star * std::sqrt(x.R_star * x.delta) * x.delta;
    const double xi_len = k_t > 0 ? 2.0 * u01(rng) * p.mu * fn_el / k_t : 1e-7 * u01(rng);
    double t[3] = {u(rng), u(rng), u(rng)};
    const double tn = t[0] * x.n[0] + t[1] * x.n[1] + t[2] * x.n[2];
    double tl = 0;
    for (int k = 0; k < 3; ++k) {
      t[k] = t[k] - (1.0 - 0.02 * u(rng)) * tn * x.n[k];
      tl += t[k] * t[k];
    }
    tl = std::sqrt(tl);
    for (int k = 0; k < 3; ++k) x.h.xi[k] = xi_len * t[k] / tl;
    x.h.k_t = k_t * (1 + 0.01 * u(rng));
    switch (q % 16) {  // edge cases among them
      case 1: x.h = TangentialHistory{}; break;                                  // new contact
      case 2: x.delta = 0.0; break;                                               // zero overlap
      case 3: x.vn = 5.0; break;                                                  // separating: F_n clipped
      case 4:  // spring along the normal: nothing left to rotate
        x.n[0] = x.n[1] = 0.0;
        x.n[2] = 1.0;
        x.h.xi[0] = x.h.xi[1] = 0.0;
        x.h.xi[2] = 1e-7;
        break;
      case 5: for (double& v : x.vt) v = 0.0; break;                              // no slip velocity
      case 6: x.delta = 0.0; x.h = TangentialHistory{}; for (double& v : x.vt) v = 0.0; x.vn = 0.0; break;
      default: break;
    }
  }
  return c;
}

void fill_batch(ContactBatch& b, const std::vector<ContactIn>& c, std::vector<TangentialHistory>& H,
                std::uint32_t offset) {
  using B = ContactBatch;
  b.reserve(c.size());
  const std::uint32_t nc = static_cast<std::uint32_t>(c.size());
  // history records in another order than the contacts, with records no contact owns between
  H.assign(3 * c.size() + 5, TangentialHistory{{1.5, -2.5, 3.5}, 4.5});
  for (std::uint32_t q = 0; q < nc; ++q) {
    const std::uint32_t k = (offset + 3 * (nc - 1 - q)) % static_cast<std::uint32_t>(H.size());
    b.k[q] = k;
    H[k] = c[q].h;
    b.column(B::nx)[q] = c[q].n[0];
    b.column(B::ny)[q] = c[q].n[1];
    b.column(B::nz)[q] = c[q].n[2];
    b.column(B::delta)[q] = c[q].delta;
    b.column(B::R_star)[q] = c[q].R_star;
    b.column(B::m_star)[q] = c[q].m_star;
    b.column(B::vn)[q] = c[q].vn;
    b.column(B::vtx)[q] = c[q].vt[0];
    b.column(B::vty)[q] = c[q].vt[1];
    b.column(B::vtz)[q] = c[q].vt[2];
  }
  // the tails hold garbage, which the kernels must not take up
  for (std::size_t q = nc; q < b.stride; ++q)
    for (int col = 0; col < B::kColumns; ++col) b.column(static_cast<B::Column>(col))[q] = 1e300;
}

ContactOut read_out(ContactBatch& b, const std::vector<TangentialHistory>& H, const ContactIn& in,
                    std::uint32_t q) {
  using B = ContactBatch;
  ContactOut o{};
  o.fn = b.column(B::fn)[q];
  o.sqrt_Rd = b.column(B::sqrt_Rd)[q];
  o.sqrt_Sm = b.column(B::sqrt_Sm)[q];
  o.ft[0] = b.column(B::ftx)[q];
  o.ft[1] = b.column(B::fty)[q];
  o.ft[2] = b.column(B::ftz)[q];
  // the torque on i as the scatter forms it: -a_i n x F_t
  const double* n = in.n;
  o.torque[0] = -in.ai * (n[1] * o.ft[2] - n[2] * o.ft[1]);
  o.torque[1] = -in.ai * (n[2] * o.ft[0] - n[0] * o.ft[2]);
  o.torque[2] = -in.ai * (n[0] * o.ft[1] - n[1] * o.ft[0]);
  const TangentialHistory& h = H[b.k[q]];
  for (int k = 0; k < 3; ++k) o.xi[k] = h.xi[k];
  o.k_t = h.k_t;
  return o;
}

// Every contact alone (its own batch of one: a vector level fills the other lanes), so that the
// energy channels are per contact too.
std::vector<ContactOut> evaluate_one_by_one(SimdLevel level, const PairParams& p,
                                            const std::vector<ContactIn>& c) {
  std::vector<ContactOut> out;
  for (std::uint32_t q = 0; q < c.size(); ++q) {
    ContactBatch b;
    std::vector<TangentialHistory> H;
    fill_batch(b, {c[q]}, H, q);
    const LawSums s = evaluate_contact_laws(level, p, b, 1, H.data(), kDt, true, true, true);
    ContactOut o = read_out(b, H, c[q], 0);
    o.normal_damping = s.normal_damping;
    o.t_damping = s.tangential.damping;
    o.t_sliding = s.tangential.sliding;
    o.t_stiffness = s.tangential.stiffness;
    o.power = s.power;
    out.push_back(o);
  }
  return out;
}

PairParams flow_flow() {
  const Material m;
  return mix_pair(m, m.restitution, m.friction, DampingModel::calibrated);
}
PairParams flow_base() {
  const Material m;
  return mix_pair(m, 0.6, 0.3, DampingModel::calibrated);
}

// The scales of a contact's quantities: the magnitude of the terms each is made of.
struct Scales {
  double fn, ft, xi, k_t, torque, e_normal, e_tangential, power;
};
Scales scales_of(const PairParams& p, const ContactIn& in) {
  Scales s{};
  const double sR = std::sqrt(in.R_star * in.delta), sSm = std::sqrt(2.0 * p.E_star * sR * in.m_star);
  const double f_el = 4.0 / 3.0 * p.E_star * sR * in.delta, f_damp = p.c_n * sSm * std::abs(in.vn);
  s.fn = f_el + f_damp;
  const double k_t = 8.0 * p.G_star * sR, g_t = p.c_t * p.kt_over_Sn * sSm;
  const double xi0 = std::sqrt(in.h.xi[0] * in.h.xi[0] + in.h.xi[1] * in.h.xi[1] + in.h.xi[2] * in.h.xi[2]);
  const double vt = std::sqrt(in.vt[0] * in.vt[0] + in.vt[1] * in.vt[1] + in.vt[2] * in.vt[2]);
  s.ft = k_t * (xi0 + vt * kDt) + g_t * vt + p.mu * s.fn;
  s.xi = xi0 + vt * kDt + (k_t > 0 ? s.ft / k_t : 0.0);
  s.k_t = k_t;
  s.torque = in.ai * s.ft;
  s.e_normal = std::abs(in.vn) * s.fn * kDt;
  s.e_tangential = s.ft * (s.xi + vt * kDt) + 0.5 * s.xi * s.xi * (k_t + std::abs(in.h.k_t));
  s.power = s.fn * std::abs(in.vn) + s.ft * vt;
  return s;
}

// Round-off tolerance, relative to a quantity's scale: the laws take about 30 roundings from
// the inputs to any result, each of at most 2^-53 = 1.1e-16 of the scale; FMA (avx2, avx512)
// changes where a rounding happens, not how many. 1e-14 is 90 such units (measured: at most
// 5.5e-16, sse2 0).
constexpr double kRoundOff = 1e-14;

#define EXPECT_ROUNDOFF(a, b, scale, what)                                                      \
  EXPECT_LE(std::abs((a) - (b)), kRoundOff * (scale) + 1e-300)                                  \
      << what << ": " << (a) << " against scalar " << (b) << " (scale " << (scale) << ")"

// Compares every contact's results; returns the largest deviation relative to its scale.
double compare(const PairParams& p, const std::vector<ContactIn>& in,
               const std::vector<ContactOut>& got, const std::vector<ContactOut>& ref,
               const char* level) {
  double worst = 0;
  auto track = [&](double a, double b, double scale) {
    if (scale > 0) worst = std::max(worst, std::abs(a - b) / scale);
  };
  for (std::size_t q = 0; q < in.size(); ++q) {
    const Scales s = scales_of(p, in[q]);
    const ContactOut &g = got[q], &r = ref[q];
    const std::string at = std::string(level) + " contact " + std::to_string(q);
    EXPECT_ROUNDOFF(g.fn, r.fn, s.fn, at + " F_n");
    EXPECT_ROUNDOFF(g.sqrt_Rd, r.sqrt_Rd, r.sqrt_Rd, at + " sqrt(R* delta)");
    EXPECT_ROUNDOFF(g.sqrt_Sm, r.sqrt_Sm, r.sqrt_Sm, at + " sqrt(S_n m*)");
    EXPECT_ROUNDOFF(g.k_t, r.k_t, s.k_t, at + " k_t");
    track(g.fn, r.fn, s.fn);
    track(g.k_t, r.k_t, s.k_t);
    for (int k = 0; k < 3; ++k) {
      EXPECT_ROUNDOFF(g.ft[k], r.ft[k], s.ft, at + " F_t[" + std::to_string(k) + "]");
      EXPECT_ROUNDOFF(g.torque[k], r.torque[k], s.torque, at + " torque[" + std::to_string(k) + "]");
      EXPECT_ROUNDOFF(g.xi[k], r.xi[k], s.xi, at + " xi[" + std::to_string(k) + "]");
      track(g.ft[k], r.ft[k], s.ft);
      track(g.xi[k], r.xi[k], s.xi);
    }
    EXPECT_ROUNDOFF(g.normal_damping, r.normal_damping, s.e_normal, at + " normal damping");
    EXPECT_ROUNDOFF(g.t_damping, r.t_damping, s.e_tangential, at + " tangential damping");
    EXPECT_ROUNDOFF(g.t_sliding, r.t_sliding, s.e_tangential, at + " sliding");
    EXPECT_ROUNDOFF(g.t_stiffness, r.t_stiffness, s.e_tangential, at + " stiffness work");
    EXPECT_ROUNDOFF(g.power, r.power, s.power, at + " power");
    track(g.normal_damping, r.normal_damping, s.e_normal);
    track(g.t_sliding, r.t_sliding, s.e_tangential);
    track(g.t_damping, r.t_damping, s.e_tangential);
    track(g.t_stiffness, r.t_stiffness, s.e_tangential);
  }
  return worst;
}

struct CaseCounts {
  int sliding = 0, sticking = 0, clipped = 0, zero_overlap = 0;
};
CaseCounts count_cases(const std::vector<ContactIn>& in, const std::vector<ContactOut>& ref) {
  CaseCounts c;
  for (std::size_t q = 0; q < in.size(); ++q) {
    if (in[q].delta == 0) ++c.zero_overlap;
    if (in[q].delta > 0 && ref[q].fn == 0) ++c.clipped;
    (ref[q].t_sliding != 0 ? c.sliding : c.sticking) += 1;
  }
  return c;
}

}  // namespace

TEST(SimdLevels, NamesParseAndTheReportNamesTheLevel) {
  for (SimdLevel l : {SimdLevel::automatic, SimdLevel::scalar, SimdLevel::sse2, SimdLevel::avx2,
                      SimdLevel::avx512})
    EXPECT_EQ(parse_simd_level(simd_level_name(l)), l);
  EXPECT_FALSE(parse_simd_level("avx").has_value());
  const std::vector<SimdLevel> levels = supported_simd_levels();
  ASSERT_FALSE(levels.empty());
  EXPECT_EQ(levels.front(), SimdLevel::scalar);
  EXPECT_TRUE(simd_level_supported(SimdLevel::scalar));
  std::printf("%s\n", simd_report().c_str());
  EXPECT_EQ(resolve_simd_level(SimdLevel::scalar), SimdLevel::scalar);
  for (SimdLevel l : test::kVectorLevels)
    if (!simd_level_supported(l)) {
      EXPECT_THROW(resolve_simd_level(l), std::invalid_argument) << simd_level_name(l);
    }
}

TEST(SimdLevels, AutomaticTakesTheWidestOrTheEnvironmentsChoice) {
  const char* saved = std::getenv("BASALT_SIMD");
  const std::string keep = saved ? saved : "";
  ::unsetenv("BASALT_SIMD");
  EXPECT_EQ(resolve_simd_level(SimdLevel::automatic), supported_simd_levels().back());
  ::setenv("BASALT_SIMD", "scalar", 1);
  EXPECT_EQ(resolve_simd_level(SimdLevel::automatic), SimdLevel::scalar);
  // an explicit RunSpec level is not overridden
  if (simd_level_supported(SimdLevel::sse2)) {
    EXPECT_EQ(resolve_simd_level(SimdLevel::sse2), SimdLevel::sse2);
  }
  ::setenv("BASALT_SIMD", "avx3", 1);
  try {
    resolve_simd_level(SimdLevel::automatic);
    ADD_FAILURE() << "BASALT_SIMD=avx3 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("BASALT_SIMD = \"avx3\" is not a level"), std::string::npos)
        << e.what();
  }
  if (saved) ::setenv("BASALT_SIMD", keep.c_str(), 1); else ::unsetenv("BASALT_SIMD");
}

class SimdAgainstScalar : public test::VectorLevelTest {};

// Contact by contact, each alone (energy channels per contact), flow-flow and flow-base pairs.
TEST_P(SimdAgainstScalar, EveryContactToRoundOff) {
  const SimdLevel level = GetParam();
  for (const bool base : {false, true}) {
    const PairParams p = base ? flow_base() : flow_flow();
    const std::vector<ContactIn> in = make_contacts(400, p, base);
    const std::vector<ContactOut> ref = evaluate_one_by_one(SimdLevel::scalar, p, in);
    const CaseCounts cc = count_cases(in, ref);
    std::printf("%s %s: %d sliding, %d sticking, %d clipped, %d of zero overlap\n",
                simd_level_name(level), base ? "flow-base" : "flow-flow", cc.sliding, cc.sticking,
                cc.clipped, cc.zero_overlap);
    // the set covers every branch
    EXPECT_GT(cc.sliding, 40);
    EXPECT_GT(cc.sticking, 40);
    EXPECT_GT(cc.clipped, 10);
    EXPECT_GT(cc.zero_overlap, 10);
    const std::vector<ContactOut> got = evaluate_one_by_one(level, p, in);
    const double worst = compare(p, in, got, ref, simd_level_name(level));
    std::printf("  largest deviation / scale: %.3g\n", worst);
  }
}

// Whole batches of every length up to three vectors and a long one, their tails filled with
// garbage: each contact's result agrees with scalar's to round-off (no lane leaks into another,
// the padding of the last vector adds nothing), the records of no contact are untouched, and the
// batch sums agree with scalar's to round-off of the sum of their terms' magnitudes.
TEST_P(SimdAgainstScalar, BatchesOfAnyLength) {
  const SimdLevel level = GetParam();
  const PairParams p = flow_flow();
  const std::vector<ContactIn> all = make_contacts(1003, p, false);
  std::vector<std::uint32_t> lengths;
  for (std::uint32_t n = 1; n <= 25; ++n) lengths.push_back(n);
  lengths.push_back(1003);
  for (const std::uint32_t n : lengths) {
    const std::vector<ContactIn> in(all.begin(), all.begin() + n);
    ContactBatch bs, bv;
    std::vector<TangentialHistory> Hs, Hv;
    fill_batch(bs, in, Hs, 11);
    fill_batch(bv, in, Hv, 11);
    const LawSums ss = evaluate_contact_laws(SimdLevel::scalar, p, bs, n, Hs.data(), kDt, true, true, true);
    const LawSums sv = evaluate_contact_laws(level, p, bv, n, Hv.data(), kDt, true, true, true);
    std::vector<ContactOut> ref, got;
    double abs_e[5] = {0, 0, 0, 0, 0};
    const std::vector<ContactOut> alone = evaluate_one_by_one(SimdLevel::scalar, p, in);
    for (std::uint32_t q = 0; q < n; ++q) {
      ref.push_back(read_out(bs, Hs, in[q], q));
      got.push_back(read_out(bv, Hv, in[q], q));
      ref.back().normal_damping = got.back().normal_damping = alone[q].normal_damping;
      ref.back().t_damping = got.back().t_damping = alone[q].t_damping;
      ref.back().t_sliding = got.back().t_sliding = alone[q].t_sliding;
      ref.back().t_stiffness = got.back().t_stiffness = alone[q].t_stiffness;
      ref.back().power = got.back().power = alone[q].power;
      abs_e[0] += std::abs(alone[q].normal_damping);
      abs_e[1] += std::abs(alone[q].t_damping);
      abs_e[2] += std::abs(alone[q].t_sliding);
      abs_e[3] += std::abs(alone[q].t_stiffness);
      abs_e[4] += std::abs(alone[q].power);
    }
    compare(p, in, got, ref, (std::string(simd_level_name(level)) + " n=" + std::to_string(n)).c_str());
    // the records no contact owns
    for (std::size_t k = 0; k < Hv.size(); ++k) {
      bool owned = false;
      for (std::uint32_t q = 0; q < n; ++q) owned = owned || bv.k[q] == k;
      if (!owned) {
        EXPECT_EQ(Hv[k].xi[0], 1.5);
        EXPECT_EQ(Hv[k].k_t, 4.5);
      }
    }
    // the sums: in another order, to round-off of the sum of the magnitudes
    EXPECT_ROUNDOFF(sv.normal_damping, ss.normal_damping, abs_e[0], "normal damping sum");
    EXPECT_ROUNDOFF(sv.tangential.damping, ss.tangential.damping, abs_e[1], "damping sum");
    EXPECT_ROUNDOFF(sv.tangential.sliding, ss.tangential.sliding, abs_e[2], "sliding sum");
    EXPECT_ROUNDOFF(sv.tangential.stiffness, ss.tangential.stiffness, abs_e[3], "stiffness sum");
    EXPECT_ROUNDOFF(sv.power, ss.power, abs_e[4], "power sum");
  }
}

INSTANTIATE_TEST_SUITE_P(Levels, SimdAgainstScalar, ::testing::ValuesIn(test::kVectorLevels), test::level_name);

// SSE2 has no FMA: its lanes do the scalar law's operations in the same order, so each contact's
// result is the scalar one bitwise (where the build itself does not contract, -march=native).
TEST(SimdSse2, EveryContactBitwiseScalar) {
#if defined(__FMA__)
  GTEST_SKIP() << "this build contracts a * b + c (FMA) in the scalar path";
#else
  if (!simd_level_supported(SimdLevel::sse2)) GTEST_SKIP() << "this CPU or build has no sse2 level";
  for (const bool base : {false, true}) {
    const PairParams p = base ? flow_base() : flow_flow();
    const std::vector<ContactIn> in = make_contacts(400, p, base);
    const std::vector<ContactOut> ref = evaluate_one_by_one(SimdLevel::scalar, p, in);
    const std::vector<ContactOut> got = evaluate_one_by_one(SimdLevel::sse2, p, in);
    for (std::size_t q = 0; q < in.size(); ++q) {
      EXPECT_EQ(got[q].fn, ref[q].fn) << q;
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(got[q].ft[k], ref[q].ft[k]) << q;
        EXPECT_EQ(got[q].xi[k], ref[q].xi[k]) << q;
      }
      EXPECT_EQ(got[q].k_t, ref[q].k_t) << q;
      EXPECT_EQ(got[q].t_sliding, ref[q].t_sliding) << q;
      EXPECT_EQ(got[q].t_damping, ref[q].t_damping) << q;
      EXPECT_EQ(got[q].t_stiffness, ref[q].t_stiffness) << q;
      EXPECT_EQ(got[q].normal_damping, ref[q].normal_damping) << q;
    }
  }
#endif
}
