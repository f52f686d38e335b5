// The protocol state in checkpoints: a run resumed from a checkpoint written while settling,
// while the steady-state detector was collecting, or after steady state was reached, reaches
// the same steady state at the same time and continues the same trajectory, bitwise with one
// thread; its snapshot collection continues the same list. Old and unknown format versions.
#include <unistd.h>  // getpid: temporary names unique to this process
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "basalt/dem/simulation.hpp"
#include "test_scene.hpp"

using namespace basalt::dem;
namespace fs = std::filesystem;

namespace {

using test::Scene;

// A small flowing layer on a rough base with a short, loose steady-state test, so that the
// whole protocol (fill, detection with its persistence, averaging) takes well under a second
// of simulated time. Interval checkpoints every 2000 steps, on sample steps.
Scene flowing_scene() {
  Scene s = test::small_flowing_scene(24, 5);
  s.r.t_max = 2.0;
  s.r.checkpoint_interval = 0.02;
  return s;
}

std::string tmp(const std::string& n) { return test::temp_path("basalt_dem_resume_", n); }
using test::read_bytes;
using test::write_bytes;

// Everything a trajectory comparison needs, copied once.
struct State {
  double t = 0;
  std::uint64_t step = 0;
  std::vector<std::uint32_t> id;
  std::vector<double> x, y, z, vx, vy, vz, wx, wy, wz;
  double dissipation = 0;
};
State state_of(const Engine& e) {
  auto v = [](std::span<const double> s) { return std::vector<double>(s.begin(), s.end()); };
  return {e.time(), e.step_count(), {e.id().begin(), e.id().end()}, v(e.x()), v(e.y()), v(e.z()),
          v(e.vx()), v(e.vy()), v(e.vz()), v(e.wx()), v(e.wy()), v(e.wz()), e.energy().dissipation()};
}
void expect_same_state(const State& a, const State& b) {
  EXPECT_EQ(a.t, b.t);
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.id, b.id);
  for (auto m : {&State::x, &State::y, &State::z, &State::vx, &State::vy, &State::vz, &State::wx,
                 &State::wy, &State::wz})
    EXPECT_EQ(a.*m, b.*m);
  EXPECT_EQ(a.dissipation, b.dissipation);
}
void expect_same_report(const SteadyReport& a, const SteadyReport& b) {
  EXPECT_EQ(a.reached, b.reached);
  EXPECT_EQ(a.t_steady, b.t_steady);
  EXPECT_EQ(a.relative_change, b.relative_change);
  EXPECT_EQ(a.ke_mean, b.ke_mean);
}

const Observer kNoObserver = [](const SampleView&) {};

}  // namespace

TEST(ProtocolResume, ResumedRunsKeepSteadyStateAndTrajectory) {
  Scene s = flowing_scene();
  s.r.checkpoint_path = tmp("a.bin");
  const std::string settling = tmp("settling.bin"), flowing = tmp("flowing.bin"),
                    steady = tmp("steady.bin"), snaps_a = tmp("snaps_a"), snaps_b = tmp("snaps_b");
  for (const auto& p : {s.r.checkpoint_path, settling, flowing, steady, snaps_a, snaps_b}) fs::remove_all(p);

  // The uninterrupted run, keeping copies of the interval checkpoint while settling and as it
  // stands when steady state is declared (written while the detector was collecting).
  Simulation a(s.m, s.b, s.f, s.r);
  a.set_snapshots({snaps_a, 0.01});
  a.set_progress([&](const Progress& p) {
    if (p.phase == "settle" && !fs::exists(settling) && fs::exists(s.r.checkpoint_path))
      fs::copy_file(s.r.checkpoint_path, settling);
  }, 0.0);
  a.fill();
  const SteadyReport ra = a.run_to_steady();
  ASSERT_TRUE(ra.reached);
  ASSERT_TRUE(fs::exists(settling));
  fs::copy_file(s.r.checkpoint_path, flowing);
  const State at_steady = state_of(a.engine());
  const double t_flow_start = a.protocol().t_flow_start;
  std::printf("filled at t = %.3f s, steady at t = %.3f s (step %llu), %zu flow particles\n",
              t_flow_start, ra.t_steady, static_cast<unsigned long long>(at_steady.step), a.n_flow());
  a.average(0.03, kNoObserver);
  a.save_checkpoint(steady);
  a.average(0.03, kNoObserver);
  const State at_end = state_of(a.engine());

  RunSpec rb = s.r;
  rb.checkpoint_interval = 0;
  rb.checkpoint_path = tmp("b.bin");
  {  // resumed while settling: fill() finishes the settling, then the same detection
    Simulation b(s.m, s.b, s.f, rb);
    const ResumeInfo info = b.resume(settling);
    EXPECT_TRUE(info.protocol_restored);
    EXPECT_EQ(info.version, 4u);
    EXPECT_EQ(info.phase, ProtocolPhase::settling);
    b.fill();
    EXPECT_EQ(b.protocol().t_flow_start, t_flow_start);
    expect_same_report(b.run_to_steady(), ra);
    expect_same_state(state_of(b.engine()), at_steady);
  }
  {  // resumed while the detector was collecting: its window and persistence carry over
    Simulation b(s.m, s.b, s.f, rb);
    const ResumeInfo info = b.resume(flowing);
    EXPECT_EQ(info.phase, ProtocolPhase::flowing);
    EXPECT_LE(info.t, ra.t_steady);  // equal when steady state falls on a checkpoint step
    EXPECT_THROW(b.fill(), std::logic_error);
    expect_same_report(b.run_to_steady(), ra);
    EXPECT_EQ(b.protocol().t_flow_start, t_flow_start);
    expect_same_state(state_of(b.engine()), at_steady);
  }
  {  // resumed after steady state: not detected again, the same trajectory, the same snapshots
    Simulation b(s.m, s.b, s.f, rb);
    b.set_snapshots({snaps_b, 0.01});
    const ResumeInfo info = b.resume(steady);
    EXPECT_EQ(info.phase, ProtocolPhase::steady);
    const std::uint64_t step0 = b.engine().step_count();
    expect_same_report(b.run_to_steady(), ra);
    EXPECT_EQ(b.engine().step_count(), step0) << "a steady run must not run the detector again";
    b.average(0.03, kNoObserver);
    expect_same_state(state_of(b.engine()), at_end);
    ASSERT_EQ(b.snapshots().size(), a.snapshots().size());
    for (std::size_t k = 0; k < a.snapshots().size(); ++k) {
      EXPECT_EQ(b.snapshots()[k].step, a.snapshots()[k].step);
      EXPECT_EQ(b.snapshots()[k].t, a.snapshots()[k].t);
      EXPECT_EQ(b.snapshots()[k].file, a.snapshots()[k].file);
    }
    // the collection lists the snapshots from before the resume too, and those written after
    // it are the same bytes
    EXPECT_EQ(read_bytes(snaps_b + "/snapshots.pvd"), read_bytes(snaps_a + "/snapshots.pvd"));
    const std::string last = a.snapshots().back().file;
    ASSERT_GT(a.snapshots().back().step, step0);
    EXPECT_EQ(read_bytes(snaps_b + "/" + last), read_bytes(snaps_a + "/" + last));
  }
  for (const auto& p : {s.r.checkpoint_path, rb.checkpoint_path, settling, flowing, steady, snaps_a, snaps_b})
    fs::remove_all(p);
}

// The averaging window is part of the protocol: a checkpoint written inside a sampling step of
// the window (before the protocol took that sample) resumes with the observer's stored state,
// takes the owed sample first, with the contact records of that step, and sees exactly the
// samples of the uninterrupted window.
TEST(ProtocolResume, AveragingWindowResumesWithTheSameSamples) {
  Scene s = flowing_scene();
  s.r.checkpoint_path = tmp("avg_a.bin");
  const std::string inside = tmp("avg_inside.bin");
  for (const auto& p : {s.r.checkpoint_path, inside}) fs::remove_all(p);
  // What an observer accumulates: samples, sum of t, of the velocities, of contacts and their
  // forces; its state is those numbers.
  struct Digest {
    double n = 0, t = 0, vx = 0, contacts = 0, fx = 0;
    void add(const SampleView& v) {
      n += 1;
      t += v.t;
      for (double u : v.vx) vx += u;
      contacts += static_cast<double>(v.contacts.size());
      for (const auto& c : v.contacts) fx += c.f[0];
    }
    std::string bytes() const { return std::string(reinterpret_cast<const char*>(this), sizeof(Digest)); }
  };
  constexpr std::uint64_t kWindow = 6000;  // steps; checkpoints every 2000, on sampling steps

  Simulation a(s.m, s.b, s.f, s.r);
  a.fill();
  ASSERT_TRUE(a.run_to_steady().reached);
  EXPECT_THROW(a.average_until(kWindow, kNoObserver), std::logic_error);
  a.begin_averaging();
  const std::uint64_t start = a.engine().step_count();
  Digest da;
  a.set_observer_state([&da] { return da.bytes(); });
  std::uint64_t copied_at = 0;
  a.average_until(kWindow, [&](const SampleView& v) {
    // this step's interval checkpoint was written inside it, before this sample
    if (!copied_at && v.step > start + 2000 && v.step % 2000 == 0) {
      fs::copy_file(s.r.checkpoint_path, inside);
      copied_at = v.step;
    }
    da.add(v);
  }, /*with_contacts=*/true);
  ASSERT_NE(copied_at, 0u) << "no interval checkpoint inside the window";
  EXPECT_EQ(a.averaged_steps(), kWindow);
  EXPECT_GT(da.contacts, 0);
  const State at_end = state_of(a.engine());

  RunSpec rb = s.r;
  rb.checkpoint_interval = 0;
  rb.checkpoint_path = tmp("avg_b.bin");
  Simulation b(s.m, s.b, s.f, rb);
  const ResumeInfo info = b.resume(inside);
  EXPECT_EQ(info.phase, ProtocolPhase::averaging);
  EXPECT_EQ(b.engine().step_count(), copied_at);
  EXPECT_DOUBLE_EQ(info.averaged_s, static_cast<double>(copied_at - start) * b.engine().dt());
  Digest db;
  ASSERT_EQ(b.resumed_observer_state().size(), sizeof(Digest));
  std::memcpy(&db, b.resumed_observer_state().data(), sizeof(Digest));
  EXPECT_LT(db.n, da.n);
  b.begin_averaging();  // resumed inside the window: changes nothing
  EXPECT_EQ(b.averaged_steps(), copied_at - start);
  b.average_until(kWindow, [&](const SampleView& v) { db.add(v); }, /*with_contacts=*/true);
  EXPECT_EQ(db.n, da.n);
  EXPECT_EQ(db.t, da.t);
  EXPECT_EQ(db.vx, da.vx);
  EXPECT_EQ(db.contacts, da.contacts);
  EXPECT_EQ(db.fx, da.fx);
  expect_same_state(state_of(b.engine()), at_end);
  for (const auto& p : {s.r.checkpoint_path, rb.checkpoint_path, inside}) fs::remove_all(p);
}

TEST(ProtocolResume, SnapshotsFollowTheInterval) {
  Scene s = flowing_scene();
  s.r.checkpoint_interval = 0;
  const std::string dir = tmp("snaps_interval");
  fs::remove_all(dir);
  Simulation sim(s.m, s.b, s.f, s.r);
  sim.set_snapshots({dir, 0.01});  // every 1000 steps
  sim.fill();
  sim.average(0.02, kNoObserver);
  const std::uint64_t steps = sim.engine().step_count();
  // t = 0 (the inserted particles), then every 1000 steps through settling and averaging
  ASSERT_EQ(sim.snapshots().size(), steps / 1000 + 1);
  for (std::size_t k = 0; k < sim.snapshots().size(); ++k) {
    const auto& e = sim.snapshots()[k];
    EXPECT_EQ(e.step, 1000 * k);
    char name[64];
    std::snprintf(name, sizeof name, "snap_%09zu.vtu", 1000 * k);
    EXPECT_EQ(e.file, name);
    EXPECT_TRUE(fs::exists(dir + "/" + e.file));
  }
  EXPECT_NEAR(sim.snapshots().back().t, 0.01 * static_cast<double>(sim.snapshots().size() - 1), 1e-9);
  std::size_t files = 0;
  for (const auto& f : fs::directory_iterator(dir)) {
    EXPECT_EQ(f.path().string().find(".tmp"), std::string::npos) << f.path();
    ++files;
  }
  EXPECT_EQ(files, sim.snapshots().size() + 1);  // + snapshots.pvd
  const std::string pvd = read_bytes(dir + "/snapshots.pvd");
  for (const auto& e : sim.snapshots()) EXPECT_NE(pvd.find("file=\"" + e.file + "\""), std::string::npos);
  fs::remove_all(dir);

  // LAMMPS format: one dump file per snapshot, no collection
  const std::string ldir = tmp("snaps_lammps");
  fs::remove_all(ldir);
  Simulation l(s.m, s.b, s.f, s.r);
  l.set_snapshots({ldir, 0.05, SnapshotFormat::lammps, false});
  l.fill();
  ASSERT_FALSE(l.snapshots().empty());
  EXPECT_FALSE(fs::exists(ldir + "/snapshots.pvd"));
  EXPECT_NE(l.snapshots().back().file.find(".lammpstrj"), std::string::npos);
  std::ifstream frame(ldir + "/" + l.snapshots().back().file);
  std::size_t atoms = 0, header_atoms = 0;
  bool in_atoms = false;
  for (std::string line; std::getline(frame, line);) {
    if (line == "ITEM: NUMBER OF ATOMS") {
      std::getline(frame, line);
      header_atoms = std::stoul(line);
    } else if (in_atoms) {
      ++atoms;
      EXPECT_EQ(line.substr(line.find(' '), 3), " 1 ") << "base excluded: " << line;
    }
    if (line.rfind("ITEM: ATOMS", 0) == 0) in_atoms = true;
  }
  EXPECT_EQ(atoms, header_atoms);
  EXPECT_GE(atoms, l.n_flow());  // the last snapshot may precede the cut at H
  fs::remove_all(ldir);
}

TEST(ProtocolResume, VersionsTwoAndThreeAreReadAndOthersAreRefused) {
  Scene s = flowing_scene();
  s.r.checkpoint_interval = 0;
  const std::string v4 = tmp("v4.bin"), v3 = tmp("v3.bin"), v2 = tmp("v2.bin"), v99 = tmp("v99.bin"),
                    longer = tmp("longer.bin");
  Simulation a(s.m, s.b, s.f, s.r);
  a.save_checkpoint(v4);
  const std::string bytes = read_bytes(v4);
  // Version 4 = version 2 + (count, contact records: none here) + (length, protocol bytes) +
  // checksum; version 3 lacks the records and the checksum. The version is after the magic.
  const std::string body = bytes.substr(0, bytes.size() - 8);
  const auto prot = body.rfind("PROT");
  ASSERT_NE(prot, std::string::npos);
  const auto set_version = [](std::string b, std::uint32_t v) {
    b.replace(8, 4, reinterpret_cast<const char*>(&v), 4);
    return b;
  };
  write_bytes(v3, set_version(body.substr(0, prot - 16) + body.substr(prot - 8), 3));
  write_bytes(v2, set_version(body.substr(0, prot - 16), 2));
  write_bytes(v99, set_version(bytes, 99));
  write_bytes(longer, set_version(body.substr(0, prot - 16) + body.substr(prot - 8) + "x", 3));

  Simulation b(s.m, s.b, s.f, s.r);
  const ResumeInfo i4 = b.resume(v4);
  EXPECT_EQ(i4.version, 4u);
  EXPECT_TRUE(i4.protocol_restored);
  const ResumeInfo i3 = b.resume(v3);
  EXPECT_EQ(i3.version, 3u);
  EXPECT_TRUE(i3.protocol_restored);
  const ResumeInfo i2 = b.resume(v2);
  EXPECT_EQ(i2.version, 2u);
  EXPECT_FALSE(i2.protocol_restored);
  EXPECT_EQ(i2.phase, ProtocolPhase::none);
  try {
    b.resume(v99);
    FAIL() << "version 99 accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(v99), std::string::npos) << what;
    EXPECT_NE(what.find("version 99"), std::string::npos) << what;
  }
  try {
    b.resume(longer);
    FAIL() << "a checkpoint with a trailing byte accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("trailing"), std::string::npos) << e.what();
  }
  for (const auto& p : {v4, v3, v2, v99, longer}) fs::remove(p);
}

// h_stop resumes too: from a checkpoint written while a stage was being held, the same stages
// (every number bitwise), the same theta_stop and h_stop and the same final state; from one
// written after it finished, the stored result without a step.
TEST(ProtocolResume, HstopResumesTheStageItWasHolding) {
  Scene s = flowing_scene();
  s.r.t_max = 4.0;
  s.r.checkpoint_path = tmp("hstop_a.bin");
  const std::string mid = tmp("hstop_mid.bin"), done = tmp("hstop_done.bin");
  for (const auto& p : {s.r.checkpoint_path, mid, done}) fs::remove_all(p);
  HstopSpec spec;
  spec.hold_time = 0.05;
  spec.step_deg = 3.7;  // angles 20.3, 16.6, ...: not all recovered exactly from gravity
  Simulation a(s.m, s.b, s.f, s.r);
  a.set_progress([&](const Progress& p) {
    if (p.phase == "hstop" && a.protocol().hstop_stages.size() == 2 && !fs::exists(mid))
      fs::copy_file(s.r.checkpoint_path, mid);
  }, 0.0);
  a.fill();
  const HstopResult ra = a.run_hstop(spec);
  ASSERT_TRUE(ra.found);
  ASSERT_GE(ra.stages.size(), 3u) << "the resume must fall inside the protocol";
  ASSERT_TRUE(fs::exists(mid));
  std::printf("h_stop: %zu stages, theta_stop = %.1f deg, h_stop = %.3f d, t = %.3f s\n",
              ra.stages.size(), ra.theta_stop_deg, ra.h_stop_over_d, a.engine().time());
  const State at_end = state_of(a.engine());
  a.save_checkpoint(done);

  RunSpec rb = s.r;
  rb.checkpoint_interval = 0;
  rb.checkpoint_path = tmp("hstop_b.bin");
  const auto expect_same_result = [&](const HstopResult& r) {
    EXPECT_EQ(r.found, ra.found);
    EXPECT_EQ(r.theta_stop_deg, ra.theta_stop_deg);
    EXPECT_EQ(r.h_stop, ra.h_stop);
    ASSERT_EQ(r.stages.size(), ra.stages.size());
    for (std::size_t k = 0; k < r.stages.size(); ++k) {
      EXPECT_EQ(r.stages[k].theta_deg, ra.stages[k].theta_deg) << k;
      EXPECT_EQ(r.stages[k].state, ra.stages[k].state) << k;
      EXPECT_EQ(r.stages[k].ke_start, ra.stages[k].ke_start) << k;
      EXPECT_EQ(r.stages[k].ke_end, ra.stages[k].ke_end) << k;
      EXPECT_EQ(r.stages[k].relative_change, ra.stages[k].relative_change) << k;
    }
  };
  {
    Simulation b(s.m, s.b, s.f, rb);
    const ResumeInfo info = b.resume(mid);
    EXPECT_EQ(info.phase, ProtocolPhase::hstop);
    EXPECT_LT(info.t, a.engine().time());
    // (the last interval checkpoint before the second stage ended: inside stage 1 or 2)
    const std::size_t held = b.protocol().hstop_stages.size();
    EXPECT_GE(held, 1u);
    ASSERT_LT(held, ra.stages.size());
    EXPECT_EQ(b.theta_deg(), ra.stages[held].theta_deg) << "the slope of the stage being held";
    expect_same_result(b.run_hstop(spec));
    expect_same_state(state_of(b.engine()), at_end);
  }
  {
    Simulation b(s.m, s.b, s.f, rb);
    b.resume(done);
    const std::uint64_t step0 = b.engine().step_count();
    expect_same_result(b.run_hstop(spec));
    EXPECT_EQ(b.engine().step_count(), step0) << "a finished h_stop must not step again";
  }
  for (const auto& p : {s.r.checkpoint_path, rb.checkpoint_path, mid, done}) fs::remove_all(p);
}
