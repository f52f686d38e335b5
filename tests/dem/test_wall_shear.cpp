// The rheometer with walls (dem/include/basalt/dem/wall_shear.hpp): the momentum the walls give
// the grains and the lid's own balance, step by step; the imposed stresses carried across the gap;
// a yield stress below which the cell stops; determinism; refusals.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <random>
#include <stdexcept>
#include <string>

#include "basalt/dem/binary_io.hpp"
#include "basalt/dem/engine.hpp"
#include "basalt/dem/wall_shear.hpp"

using namespace basalt::dem;

namespace {

Material campaign_grains() { return Material{}; }  // the paper's grains, diameters +-10 %

BaseSpec lattice(double epsilon) {
  BaseSpec b;
  b.kind = BaseKind::lattice;
  b.size_ratio = 2.0;
  b.spacing = epsilon;
  b.particle_friction = 0.5;
  return b;
}

WallShearSpec small_cell(int n, double mu, double U0) {
  WallShearSpec s;
  s.pressure = 1400.0;
  s.friction_ratio = mu;
  s.particles = n;
  s.L_over_d = 5.0;
  s.W_over_d = 5.0;
  s.initial_wall_speed = U0;
  return s;
}

double mean_of(const WallShearResult& r, double t_from, double (*f)(const WallShearRow&)) {
  double s = 0;
  int n = 0;
  for (const auto& row : r.series)
    if (row.t >= t_from) s += f(row), ++n;
  return s / n;
}

void check_momentum_balance(const BaseSpec& base) {
  WallShearSpec s = small_cell(200, 0.466, 2.0);
  s.gravity_deg = 25.0;
  s.insert_fraction = 0.35;
  s.servo_speed = 0.5;  // packed within a few hundredths of a second
  s.t_hold = 0.01;
  s.t_develop = 0.01;
  s.t_average = 0.15;
  s.sample_interval = s.dt;  // every step a row
  double lowest = 1e300, highest = -1e300;  // the grains' lowest bottom, highest top above the lid
  const WallShearResult r = run_wall_shear(campaign_grains(), base, s, [&](const WallShearFrame& f) {
    for (std::size_t i = 0; i < f.z.size(); ++i) {
      lowest = std::min(lowest, f.z[i] - f.radius[i]);
      highest = std::max(highest, f.z[i] + f.radius[i] - f.lid_z);
    }
  });
  ASSERT_GT(r.series.size(), 4000u);
  const double A = r.L * r.W, pull = s.friction_ratio * s.pressure * A;
  const double weight[3] = {r.grain_mass * 9.81 * std::sin(25.0 * M_PI / 180.0), 0.0,
                            -r.grain_mass * 9.81 * std::cos(25.0 * M_PI / 180.0)};
  double impulse[3] = {0, 0, 0}, lid_impulse = 0, scale = 0;
  std::size_t released = 0;
  for (std::size_t n = 1; n < r.series.size(); ++n) {
    const WallShearRow &a = r.series[n - 1], &b = r.series[n];
    for (int k = 0; k < 3; ++k)
      impulse[k] += s.dt * weight[k] - 0.5 * s.dt * (a.bottom_force[k] + a.lid_force[k] + b.bottom_force[k] + b.lid_force[k]);
    scale += s.dt * (std::abs(a.bottom_force[2]) + std::abs(a.lid_force[2]));
    if (b.released) {  // both half kicks of the step to b follow the force
      if (released == 0) released = n - 1;
      lid_impulse += 0.5 * s.dt * (2.0 * pull + a.lid_force[0] + b.lid_force[0]);
    }
  }
  const WallShearRow &first = r.series.front(), &last = r.series.back();
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(last.momentum[k] - first.momentum[k], impulse[k], 1e-9 * scale) << "component " << k;
  EXPECT_GT(scale, 0.5 * s.pressure * A * s.t_average);  // the walls carried the grains for most of the run
  ASSERT_GT(released, 0u) << "the lid was never released";
  EXPECT_LT(released, 3 * r.series.size() / 4);
  EXPECT_GT(std::abs(last.lid_speed - r.series[released].lid_speed), 0.01);  // the lid's speed did change
  EXPECT_NEAR(r.lid_mass * (last.lid_speed - r.series[released].lid_speed), lid_impulse, 1e-9 * pull * s.t_average);
  // no grain passed a wall: at most an overlap below the bottom's floor (the flat plane, the
  // random base's floor at -d_b, a lattice's spheres' centres at -d_b/2) and above the lid's
  const double d = campaign_grains().d, floor = base.kind == BaseKind::flat ? 0.0 : -0.5 * d;
  EXPECT_GT(lowest, floor - 0.05 * d);
  EXPECT_LT(highest, -floor + 0.05 * d);
}

}  // namespace

// Velocity Verlet changes the grains' momentum by dt (F_n + F_n+1)/2 a step, where the grains'
// forces sum to their weight minus the forces they put on the two walls (their own pairs cancel);
// the lid's speed changes by dt (mu P A + F_lid,x)/M_lid, a half step with each step's force once
// it is released. Every step is sampled, so both hold over the run to round-off: a wall force
// accounted with the wrong sign, once, or on the wrong body, or gravity applied other than once,
// fails. Gravity is tilted as on a 25 deg incline (the cell as a chute layer under a lid).
TEST(WallShear, TheWallsGiveTheGrainsTheirMomentumAndTheLidItsSpeed) { check_momentum_balance(lattice(0.299)); }

// The same on the chute's other bases: the flat plane (its own friction mu_pw), and a random base
// standing on its floor, where the spheres and the floor both push back.
TEST(WallShear, OnTheFlatPlaneAndOnARandomBaseTheBalancesHoldToo) {
  BaseSpec flat;
  flat.kind = BaseKind::flat;
  flat.wall_friction = 0.5;
  check_momentum_balance(flat);
  BaseSpec random = lattice(-1.0);
  random.kind = BaseKind::random;
  random.roughness = 0.34;
  check_momentum_balance(random);
}

// In steady shear the shear stress is the same on every plane parallel to the walls: the bottom,
// held at rest, carries the mu P pulling the lid, and the servo makes the grains carry P. The
// R_a = 0.55 lattice holds its lowest grains, so the cell reaches its steady state quickly.
TEST(WallShear, CarriesTheImposedStressesAcrossTheGap) {
  WallShearSpec s = small_cell(400, 0.466, 2.5);
  s.L_over_d = 6.0;
  s.W_over_d = 6.0;
  s.t_hold = 0.2;
  s.t_develop = 0.6;
  s.t_average = 0.6;
  s.sample_interval = 0.0005;  // the contact forces are instantaneous: many samples for their means
  const WallShearResult r = run_wall_shear(campaign_grains(), lattice(0.927), s);
  const double PA = s.pressure * r.L * r.W;
  const double lid_z = mean_of(r, s.t_develop, [](const WallShearRow& w) { return w.lid_force[2]; });
  const double bottom_z = mean_of(r, s.t_develop, [](const WallShearRow& w) { return w.bottom_force[2]; });
  const double bottom_x = mean_of(r, s.t_develop, [](const WallShearRow& w) { return w.bottom_force[0]; });
  EXPECT_NEAR(lid_z / PA, 1.0, 0.05);
  EXPECT_NEAR(-bottom_z / PA, 1.0, 0.05);
  EXPECT_NEAR(bottom_x / -bottom_z, s.friction_ratio, 0.04);
  EXPECT_GT(r.series.back().lid_speed, 1.0);  // flowing
}

// A layer of frictional grains has a yield stress: pulled at mu = 0.15, far below the grains'
// mu_s (0.35), the lid comes to rest from 1 m/s; at tan(25 deg) (above) it keeps moving.
TEST(WallShear, StopsBelowTheGrainsYieldStress) {
  WallShearSpec s = small_cell(300, 0.15, 1.0);
  s.t_hold = 0.05;
  s.t_develop = 0.5;
  s.t_average = 0.1;
  const WallShearResult r = run_wall_shear(campaign_grains(), lattice(0.927), s);
  EXPECT_LT(std::abs(r.series.back().lid_speed), 0.05);
}

TEST(WallShear, IsBitwiseReproducibleForASeedAndDiffersForAnother) {
  WallShearSpec s = small_cell(150, 0.466, 1.0);
  s.t_hold = 0.01;
  s.t_develop = 0.01;
  s.t_average = 0.02;
  s.sample_interval = 0.001;
  const WallShearResult a = run_wall_shear(campaign_grains(), lattice(0.299), s);
  const WallShearResult b = run_wall_shear(campaign_grains(), lattice(0.299), s);
  s.seed = 2;
  const WallShearResult c = run_wall_shear(campaign_grains(), lattice(0.299), s);
  ASSERT_EQ(a.series.size(), b.series.size());
  bool differs = false;
  for (std::size_t n = 0; n < a.series.size(); ++n) {
    EXPECT_EQ(a.series[n].lid_speed, b.series[n].lid_speed);
    EXPECT_EQ(a.series[n].kinetic_energy, b.series[n].kinetic_energy);
    EXPECT_EQ(a.series[n].lid_force[2], b.series[n].lid_force[2]);
    differs = differs || a.series[n].kinetic_energy != c.series[n].kinetic_energy;
  }
  EXPECT_TRUE(differs);
}

// The pair lists hold every pair within the skin at their rebuild and are rebuilt before one
// could have closed it; a contact's order in the force sums is the lists' canonical one (i < j,
// then j; grain, then wall sphere). So a run does not depend on the skin: with a skin of 0.15 d
// (a rebuild every few steps) and 0.8 d (one in many) the rows are bitwise the same on a slipping
// lattice, whose grains outrun the affine field most. A rebuild criterion that let a contact
// be missed, or a list that lost one, fails.
TEST(WallShear, NoContactIsMissedWhateverTheSkin) {
  WallShearSpec s = small_cell(400, 0.466, 2.0);
  s.L_over_d = s.W_over_d = 7.0;  // three neighbour distances across with the thicker skin
  s.t_hold = 0.01;
  s.t_develop = 0.02;
  s.t_average = 0.08;
  s.sample_interval = 0.0005;
  s.skin_over_d = 0.15;
  const WallShearResult thin = run_wall_shear(campaign_grains(), lattice(0.299), s);
  s.skin_over_d = 0.8;
  const WallShearResult thick = run_wall_shear(campaign_grains(), lattice(0.299), s);
  ASSERT_EQ(thin.series.size(), thick.series.size());
  EXPECT_GT(thin.rebuilds, 3 * thick.rebuilds);  // the criterion did act differently
  for (std::size_t n = 0; n < thin.series.size(); ++n) {
    ASSERT_EQ(thin.series[n].kinetic_energy, thick.series[n].kinetic_energy) << "row " << n;
    ASSERT_EQ(thin.series[n].lid_speed, thick.series[n].lid_speed) << "row " << n;
    ASSERT_EQ(thin.series[n].lid_force[0], thick.series[n].lid_force[0]) << "row " << n;
  }
}

TEST(WallShear, RefusesWallsAndSpecsOutsideItsRanges) {
  BaseSpec striped = lattice(0.299);  // two lattice stretches: not one base
  striped.second_from_over_d = 5.0;
  striped.second_roughness = 0.5;
  EXPECT_THROW(run_wall_shear(campaign_grains(), striped, small_cell(100, 0.4, 1.0)), std::invalid_argument);
  WallShearSpec s = small_cell(100, 0.4, 1.0);
  s.t_hold = s.t_develop + 1.0;
  EXPECT_THROW(run_wall_shear(campaign_grains(), lattice(0.299), s), std::invalid_argument);
  s = small_cell(100, 0.4, 1.0);
  s.L_over_d = 3.0;  // fewer than 3 neighbour distances across
  EXPECT_THROW(run_wall_shear(campaign_grains(), lattice(0.299), s), std::invalid_argument);
  s = small_cell(100, 2.5, 1.0);
  EXPECT_THROW(run_wall_shear(campaign_grains(), lattice(0.299), s), std::invalid_argument);
  s = small_cell(100, 0.4, 1.0);
  s.gravity_deg = 75.0;
  EXPECT_THROW(run_wall_shear(campaign_grains(), lattice(0.299), s), std::invalid_argument);
  s = small_cell(100, 0.4, 1.0);
  s.pressure = 0;
  EXPECT_THROW(run_wall_shear(campaign_grains(), lattice(0.299), s), std::invalid_argument);
}

namespace {

std::string tmp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("basalt_wall_shear_" + std::to_string(::getpid()) + "_" + name)).string();
}

WallShearSpec checkpointed_cell() {
  WallShearSpec s = small_cell(150, 0.466, 1.0);
  s.t_hold = 0.01;
  s.t_develop = 0.01;
  s.t_average = 0.04;
  s.sample_interval = 0.001;
  return s;
}

// What a caller accumulates over the kept samples: here every frame's sum of x and of vx, so that
// a resumed run's samples are compared with the uninterrupted run's, not only its rows.
struct FrameSums {
  std::vector<double> sums;
  void add(const WallShearFrame& f) {
    double x = 0, vx = 0;
    for (std::size_t i = 0; i < f.x.size(); ++i) x += f.x[i], vx += f.vx[i];
    sums.push_back(x), sums.push_back(vx), sums.push_back(static_cast<double>(f.contacts.size()));
  }
  WallShearCheckpoints checkpoints(const std::string& path, double interval, bool resume) {
    WallShearCheckpoints c;
    c.path = path;
    c.interval = interval;
    c.resume = resume;
    c.save = [this] { return std::string(reinterpret_cast<const char*>(sums.data()), sums.size() * sizeof(double)); };
    c.restore = [this](const std::string& b) {
      sums.assign(b.size() / sizeof(double), 0.0);
      std::memcpy(sums.data(), b.data(), b.size());
    };
    return c;
  }
};

// The checkpoint a finished run of checkpointed_cell() leaves at tmp_path(name).
std::string finished_run_checkpoint(const std::string& name) {
  const std::string path = tmp_path(name);
  FrameSums sums;
  run_wall_shear(campaign_grains(), lattice(0.299), checkpointed_cell(), {}, {}, sums.checkpoints(path, 0, false));
  return path;
}

void expect_same_rows(const WallShearResult& a, const WallShearResult& b) {
  ASSERT_EQ(a.series.size(), b.series.size());
  for (std::size_t n = 0; n < a.series.size(); ++n) {
    EXPECT_EQ(a.series[n].t, b.series[n].t);
    EXPECT_EQ(a.series[n].lid_speed, b.series[n].lid_speed) << "row " << n;
    EXPECT_EQ(a.series[n].lid_z, b.series[n].lid_z) << "row " << n;
    EXPECT_EQ(a.series[n].kinetic_energy, b.series[n].kinetic_energy) << "row " << n;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(a.series[n].lid_force[k], b.series[n].lid_force[k]) << "row " << n;
  }
  EXPECT_EQ(a.rebuilds, b.rebuilds);
}

}  // namespace

// A run stopped by a signal (the flag SIGINT sets) writes its state at that step; a run stopped by
// a failure leaves the last interval checkpoint. Either resumes to the uninterrupted run's rows and
// samples, bitwise: the pair lists' springs, the lid's state and the caller's accumulators all come
// back, or a row or a sample differs.
TEST(WallShear, ResumesFromACheckpointBitwiseAsTheUninterruptedRun) {
  const WallShearSpec s = checkpointed_cell();
  FrameSums whole;
  const WallShearResult a = run_wall_shear(campaign_grains(), lattice(0.299), s, [&](const WallShearFrame& f) { whole.add(f); });
  ASSERT_GT(whole.sums.size(), 90u);

  const std::string path = tmp_path("signal.bin");
  FrameSums first;
  EXPECT_THROW(run_wall_shear(campaign_grains(), lattice(0.299), s, [&](const WallShearFrame& f) { first.add(f); },
                              [](double t) { if (t > 0.0234) request_stop(); }, first.checkpoints(path, 0.005, false)),
               Interrupted);
  clear_stop_request();
  FrameSums second;
  const WallShearResult b = run_wall_shear(campaign_grains(), lattice(0.299), s, [&](const WallShearFrame& f) { second.add(f); },
                                           {}, second.checkpoints(path, 0.005, true));
  expect_same_rows(a, b);
  EXPECT_EQ(second.sums, whole.sums);

  // a failure at t = 0.032 s: the last checkpoint is the interval's at 0.030 s
  const std::string crash = tmp_path("crash.bin");
  FrameSums third;
  EXPECT_THROW(run_wall_shear(campaign_grains(), lattice(0.299), s,
                              [&](const WallShearFrame& f) {
                                if (f.t > 0.0315) throw std::runtime_error("disk gone");
                                third.add(f);
                              },
                              {}, third.checkpoints(crash, 0.01, false)),
               std::runtime_error);
  FrameSums fourth;
  const WallShearResult c = run_wall_shear(campaign_grains(), lattice(0.299), s, [&](const WallShearFrame& f) { fourth.add(f); },
                                           {}, fourth.checkpoints(crash, 0.01, true));
  expect_same_rows(a, c);
  EXPECT_EQ(fourth.sums, whole.sums);
  std::filesystem::remove(path);
  std::filesystem::remove(crash);
}

// The checkpoint a finished run leaves extends its averaging: t_average raised, it goes on to the
// rows of a run that had the longer window from the start.
TEST(WallShear, AFinishedRunsCheckpointExtendsItsAveraging) {
  WallShearSpec s = checkpointed_cell();
  const std::string path = tmp_path("extend.bin");
  FrameSums sums;
  run_wall_shear(campaign_grains(), lattice(0.299), s, [&](const WallShearFrame& f) { sums.add(f); }, {},
                 sums.checkpoints(path, 0, false));
  s.t_average = 0.06;
  FrameSums longer, whole;
  const WallShearResult b = run_wall_shear(campaign_grains(), lattice(0.299), s, [&](const WallShearFrame& f) { longer.add(f); },
                                           {}, longer.checkpoints(path, 0, true));
  const WallShearResult a = run_wall_shear(campaign_grains(), lattice(0.299), s, [&](const WallShearFrame& f) { whole.add(f); });
  expect_same_rows(a, b);
  EXPECT_EQ(longer.sums, whole.sums);
  std::filesystem::remove(path);
}

// A checkpoint resumes only its own cell, whole: another input is named with both values, a
// damaged file and another kind of file are refused, a window shorter than the checkpoint's time
// too.
TEST(WallShear, RefusesACheckpointOfAnotherCellOrDamaged) {
  const WallShearSpec s = checkpointed_cell();
  const std::string path = finished_run_checkpoint("own.bin");
  auto message = [&](const WallShearSpec& spec, const BaseSpec& base) {
    try {
      FrameSums f;
      run_wall_shear(campaign_grains(), base, spec, {}, {}, f.checkpoints(path, 0, true));
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  WallShearSpec other = s;
  other.pressure = 1500.0;
  EXPECT_NE(message(other, lattice(0.299)).find("wall_shear.pressure 1400.000000 there, 1500.000000 here"), std::string::npos)
      << message(other, lattice(0.299));
  EXPECT_NE(message(s, lattice(0.35)).find("base.spacing"), std::string::npos);
  other = s;
  other.t_average = 0.02;
  EXPECT_NE(message(other, lattice(0.299)).find("past this case's end"), std::string::npos);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.put('\x5a');
  }
  EXPECT_NE(message(s, lattice(0.299)).find("is corrupted (its checksum does not match its contents)"), std::string::npos) << message(s, lattice(0.299));
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f << "not a checkpoint at all, just some text long enough";
  }
  EXPECT_NE(message(s, lattice(0.299)).find("is not a checkpoint of basalt wall-shear"), std::string::npos);
  std::filesystem::remove(path);
}

// Damaged checkpoints, resealed with a fresh checksum or not: each is refused with a message, or
// resumes to finite rows (a changed velocity is a state), never a crash or another kind of
// failure. Byte flips and 8-byte fields set to NaN, infinities, huge, zero, -1 and all ones at
// random places of a finished run's checkpoint, resumed for 100 steps; a resumed state may also stop
// with a diagnosis of its own (an overlap beyond the bound).
TEST(WallShear, DamagedCheckpointsAreRefusedOrRunNeverCrash) {
  WallShearSpec s = checkpointed_cell();
  const std::string path = finished_run_checkpoint("fuzz.bin");
  std::string good;
  {
    std::ifstream in(path, std::ios::binary);
    good.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  ASSERT_GT(good.size(), 1000u);
  s.t_average += 100 * s.dt;
  std::mt19937_64 rng(7);
  const double fields[] = {std::nan(""), INFINITY, -INFINITY, 1e300, -1e300, 0.0, -1.0};
  int refused = 0, resumed = 0, diagnosed = 0, unsealed = 0, refused_unsealed = 0, unchanged = 0;
  constexpr int kVariants = 300;
  for (int v = 0; v < kVariants; ++v) {
    std::string bytes = good;
    const std::size_t body = bytes.size() - sizeof(std::uint64_t);
    const std::size_t at = rng() % (body - 8);
    switch (v % 3) {
      case 0: bytes[at] = static_cast<char>(bytes[at] ^ (1 << (rng() % 8))); break;
      case 1: { const double x = fields[rng() % 7]; std::memcpy(bytes.data() + at, &x, 8); break; }
      default: { const std::uint64_t x = v % 2 ? ~0ULL : (1ULL << 40); std::memcpy(bytes.data() + at, &x, 8); break; }
    }
    if (bytes == good) {  // (a field set to the value it had)
      ++unchanged;
      continue;
    }
    const bool reseal = v % 2 == 0;
    if (!reseal) ++unsealed;
    if (reseal) {
      const std::uint64_t c = detail::checksum(bytes.data(), body);
      std::memcpy(bytes.data() + body, &c, sizeof(c));
    }
    {
      std::ofstream out(path, std::ios::binary | std::ios::trunc);
      out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    }
    try {
      FrameSums f;
      const WallShearResult r = run_wall_shear(campaign_grains(), lattice(0.299), s, {}, {}, f.checkpoints(path, 0, true));
      for (const WallShearRow& row : r.series) ASSERT_TRUE(std::isfinite(row.kinetic_energy) && std::isfinite(row.lid_speed));
      ++resumed;
      EXPECT_TRUE(reseal) << "variant " << v << ": a file whose checksum does not match was resumed";
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      if (what.find(path) != std::string::npos) {
        ++refused;
        if (!reseal) ++refused_unsealed;
      } else {
        ++diagnosed;
        EXPECT_TRUE(reseal) << "variant " << v << ": " << what;
        EXPECT_NE(what.find("wall shear: "), std::string::npos) << "variant " << v << ": " << what;
      }
    }
  }
  EXPECT_EQ(refused_unsealed, unsealed);  // every file with a stale checksum
  EXPECT_GT(resumed, 0);
  EXPECT_GT(refused - refused_unsealed, 0);  // the checks behind the checksum refuse some resealed ones
  std::cout << "damaged checkpoints: " << refused_unsealed << " refused by the checksum, " << refused - refused_unsealed
            << " resealed ones refused by the checks, " << resumed << " resumed, " << diagnosed
            << " resumed and stopped with a diagnosis, " << unchanged << " unchanged\n";
  std::filesystem::remove(path);
}
