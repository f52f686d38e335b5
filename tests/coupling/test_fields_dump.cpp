// LAMMPS/LIGGGHTS dump reader on a hand-written fixture (two timesteps, shuffled columns, an
// extra column, base particles, a contact dump) and its error messages on malformed input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "basalt/coupling/lammps_dump.hpp"

using namespace basalt::coupling;
namespace fs = std::filesystem;

namespace {
const fs::path data = fs::path(BASALT_SOURCE_DIR) / "tests/data/coupling";

fs::path write_temp(const std::string& name, const std::string& text) {
  const fs::path dir = fs::path(BASALT_BINARY_DIR) / "fields_dump_tests";
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

const char* header =
    "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp ff\n0 1\n0 1\n0 2\n";

// The message of the DumpFormatError thrown by reading every frame of `file`.
std::string atom_error(const fs::path& file) {
  try {
    AtomDumpReader r(file);
    AtomFrame f;
    while (r.next(f)) {
    }
  } catch (const DumpFormatError& e) {
    return e.what();
  }
  return "(no error)";
}
}  // namespace

TEST(FieldsDump, ReadsTwoTimestepsWithShuffledColumns) {
  AtomDumpReader r(data / "fields_chute.dump");
  AtomFrame f;
  ASSERT_TRUE(r.next(f));
  EXPECT_EQ(f.timestep, 1000);
  ASSERT_EQ(f.size(), 8u);
  EXPECT_EQ(f.id[2], 3);
  EXPECT_EQ(f.type[6], 2);
  EXPECT_DOUBLE_EQ(f.x[2], 0.0130);
  EXPECT_DOUBLE_EQ(f.z[2], 0.0182);
  EXPECT_DOUBLE_EQ(f.vx[2], 0.20);
  EXPECT_DOUBLE_EQ(f.vy[2], -0.01);
  EXPECT_DOUBLE_EQ(f.radius[0], 0.0025);
  ASSERT_EQ(f.mass.size(), 8u);
  EXPECT_TRUE(f.box.periodic(0));
  EXPECT_FALSE(f.box.periodic(2));
  EXPECT_DOUBLE_EQ(f.box.length(2), 0.06);
  ASSERT_TRUE(r.next(f));
  EXPECT_EQ(f.timestep, 2000);
  EXPECT_DOUBLE_EQ(f.x[0], 0.0042);
  EXPECT_FALSE(r.next(f));

  ContactDumpReader c(data / "fields_chute_contacts.dump");
  ContactFrame cf;
  ASSERT_TRUE(c.next(cf));
  ASSERT_EQ(cf.size(), 3u);
  EXPECT_EQ(cf.id1[0], 3);
  EXPECT_EQ(cf.id2[0], 1);
  EXPECT_DOUBLE_EQ(cf.fz[0], 0.020);
  EXPECT_DOUBLE_EQ(cf.fx[2], 0.004);
  ASSERT_TRUE(c.next(cf));
  EXPECT_EQ(cf.id2[1], 0);
  EXPECT_FALSE(c.next(cf));
}

TEST(FieldsDump, ImportMatchesDirectCoarseGraining) {
  ImportSettings s;
  s.flow_types = {1};
  s.base_types = {2};
  s.coarse_graining.min_phi = 0.0;
  s.coarse_graining.n_points = 12;
  const ImportResult r = import_dumps({data / "fields_chute.dump"}, {data / "fields_chute_contacts.dump"}, s);
  EXPECT_EQ(r.frames, 2u);
  EXPECT_EQ(r.n_flow, 6u);
  EXPECT_EQ(r.n_base, 2u);
  EXPECT_NEAR(r.z_base, 0.01, 1e-15);  // base centres 0.0075 + radius 0.0025
  EXPECT_NEAR(r.scales.d, 0.005, 1e-15);
  EXPECT_NEAR(r.scales.rho_p, 1.734e-4 / (4.0 / 3.0 * std::numbers::pi * std::pow(0.0025, 3)), 1e-9);
  EXPECT_DOUBLE_EQ(r.box.Lx, 0.02);

  // The same two samples fed by hand (z shifted by z_base, the contact pair swapped where id1
  // is a base particle, the base-base contact dropped, id2 = 0 a wall contact below the centre).
  ProfileAccumulator acc(r.box, r.scales, s.coarse_graining);
  AtomDumpReader reader(data / "fields_chute.dump");
  AtomFrame f;
  for (int frame = 0; frame < 2; ++frame) {
    ASSERT_TRUE(reader.next(f));
    std::vector<double> x(f.x.begin(), f.x.begin() + 6), y(f.y.begin(), f.y.begin() + 6), z(6),
        vx(f.vx.begin(), f.vx.begin() + 6), vy(f.vy.begin(), f.vy.begin() + 6),
        vz(f.vz.begin(), f.vz.begin() + 6), rad(6, 0.0025), m(6, 1.734e-4);
    for (int i = 0; i < 6; ++i) z[i] = f.z[i] - 0.01;
    std::vector<ContactSample> cs;
    auto branch = [&](int i, int j) {
      return Vec3{f.x[i] - f.x[j], f.y[i] - f.y[j], f.z[i] - f.z[j]};
    };
    if (frame == 0) {
      cs.push_back({2, {-0.002, 0.0, 0.020}, branch(2, 0), false});
      cs.push_back({0, {-0.005, 0.001, 0.041}, branch(0, 6), true});
      cs.push_back({3, {-0.004, 0.0, 0.030}, branch(3, 7), true});
    } else {
      cs.push_back({4, {-0.001, 0.0, 0.015}, branch(4, 0), false});
      cs.push_back({1, {-0.006, 0.0, 0.039}, {0, 0, z[1]}, true});
    }
    acc.add_sample({x, y, z, vx, vy, vz, rad, m}, cs);
  }
  const auto e = acc.result();
  ASSERT_EQ(e.profile.size(), r.cg.profile.size());
  for (std::size_t b = 0; b < e.profile.size(); ++b) {
    for (auto col : {&basalt::continuum::Profile::phi, &basalt::continuum::Profile::u,
                     &basalt::continuum::Profile::T, &basalt::continuum::Profile::P,
                     &basalt::continuum::Profile::tau}) {
      const double want = (e.profile.*col)[b], got = (r.cg.profile.*col)[b];
      if (std::isnan(want)) {
        EXPECT_TRUE(std::isnan(got)) << "slab " << b;
      } else {
        EXPECT_NEAR(got, want, 1e-12 * std::max(1.0, std::abs(want))) << "slab " << b;
      }
    }
  }
  EXPECT_GT(r.cg.P_base, 0.0);
  EXPECT_NEAR(r.cg.P_base, e.P_base, 1e-12);
}

TEST(FieldsDump, TimestepWindowAndStride) {
  ImportSettings s;
  s.base_types = {2};
  s.first_timestep = 1500;
  const ImportResult r = import_dumps({data / "fields_chute.dump"}, {}, s);
  EXPECT_EQ(r.frames, 1u);
  EXPECT_EQ(r.first_timestep, 2000);
  s.first_timestep = 3000;
  EXPECT_THROW(import_dumps({data / "fields_chute.dump"}, {}, s), std::runtime_error);
  // The same file twice: the repeated timesteps are skipped with a warning.
  s.first_timestep = 0;
  const ImportResult twice = import_dumps({data / "fields_chute.dump", data / "fields_chute.dump"}, {}, s);
  EXPECT_EQ(twice.frames, 2u);
  EXPECT_EQ(std::count_if(twice.warnings.begin(), twice.warnings.end(),
                          [](const std::string& w) { return w.find("repeated") != std::string::npos; }),
            2);
}

TEST(FieldsDump, MalformedAtomDumpsNameFileAndLine) {
  const std::string cols = "ITEM: ATOMS id type x y z vx vy vz radius\n";
  const std::string good1 = "1 1 0.5 0.5 0.5 0 0 0 0.1\n", good2 = "2 1 0.5 0.5 1.0 0 0 0 0.1\n";
  struct Case {
    std::string name, text, expect;
  } cases[] = {
      {"missing_column.dump", std::string(header) + "ITEM: ATOMS id type x y z vx vy radius\n" + good1 + good1,
       "missing_column.dump:9: ITEM: ATOMS lacks the column(s) vz"},
      {"short_line.dump", std::string(header) + cols + good1 + "2 1 0.5 0.5 1.0 0 0 0\n",
       "short_line.dump:11: atom line has 8 values, the ATOMS header names 9 columns"},
      {"bad_number.dump", std::string(header) + cols + good1 + "2 1 0.5 0.5 1.O 0 0 0 0.1\n",
       "bad_number.dump:11: '1.O' is not a valid number (z)"},
      {"truncated.dump", std::string(header) + cols + good1, "truncated.dump:10: file ends after 1 of 2 atoms"},
      {"triclinic.dump",
       "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS xy xz yz pp pp ff\n0 1 0\n0 1 0\n0 2 0\n" + cols +
           good1 + good2,
       "triclinic.dump:5: triclinic boxes are not supported"},
      {"no_timestep.dump", "ITEM: NUMBER OF ATOMS\n2\n", "no_timestep.dump:1: expected 'ITEM: TIMESTEP'"},
      {"bad_radius.dump", std::string(header) + cols + good1 + "2 1 0.5 0.5 1.0 0 0 0 -0.1\n",
       "bad_radius.dump:11: radius must be > 0"},
  };
  for (const auto& c : cases) {
    const std::string msg = atom_error(write_temp(c.name, c.text));
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "got: " << msg;
  }
}

TEST(FieldsDump, MalformedContactDumpsAndImportErrors) {
  const std::string atoms = std::string(header) + "ITEM: ATOMS id type x y z vx vy vz radius mass\n" +
                            "1 1 0.5 0.5 0.5 0 0 0 0.1 1\n2 1 0.5 0.5 0.7 0 0 0 0.1 1\n";
  const fs::path a = write_temp("atoms.dump", atoms);
  const std::string cbox = "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS pp pp ff\n0 1\n0 1\n0 2\n";
  ImportSettings s;
  s.z_base = 0.0;  // the particles float above zlo: the origin must be given
  // Unknown column name.
  const fs::path c1 = write_temp("c1.dump", cbox + "ITEM: ENTRIES c_a[1] c_a[2] c_b[1] c_b[2] c_b[3]\n1 2 0 0 1\n");
  try {
    import_dumps({a}, {c1}, s);
    ADD_FAILURE() << "no error";
  } catch (const DumpFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("c1.dump:9: no column 'id1'"), std::string::npos) << e.what();
  }
  // The same file read by column positions works.
  s.contact_columns = {"#1", "#2", "#3", "#4", "#5"};
  EXPECT_NO_THROW(import_dumps({a}, {c1}, s));
  // A contact with an unknown particle.
  s.contact_columns = {};
  const fs::path c2 = write_temp("c2.dump", cbox + "ITEM: ENTRIES id1 id2 fx fy fz\n1 9 0 0 1\n");
  try {
    import_dumps({a}, {c2}, s);
    ADD_FAILURE() << "no error";
  } catch (const DumpFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("c2.dump:10: contact partner 9 is neither a flow nor a base particle"), std::string::npos)
        << e.what();
  }
  // No contact frame for the atom frame's timestep.
  const fs::path c3 = write_temp("c3.dump", std::string("ITEM: TIMESTEP\n7\n") + cbox.substr(cbox.find("ITEM: NUMBER")) +
                                                "ITEM: ENTRIES id1 id2 fx fy fz\n1 2 0 0 1\n");
  EXPECT_THROW(import_dumps({a}, {c3}, s), std::runtime_error);
  // Neither mass nor density nor rho_p.
  const fs::path nomass = write_temp("nomass.dump", std::string(header) + "ITEM: ATOMS id type x y z vx vy vz radius\n" +
                                                        "1 1 0.5 0.5 0.5 0 0 0 0.1\n2 1 0.5 0.5 0.7 0 0 0 0.1\n");
  EXPECT_THROW(import_dumps({nomass}, {}, s), std::runtime_error);
  s.rho_p = 2650;
  EXPECT_NO_THROW(import_dumps({nomass}, {}, s));
}

TEST(FieldsDump, ScaledCoordinatesDiameterDensityAndUnitsItems) {
  // dump_modify units/time items, scaled positions, diameter instead of radius, density column.
  const fs::path f = write_temp("scaled.dump",
                                "ITEM: UNITS\nsi\nITEM: TIME\n0.01\nITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n2\n"
                                "ITEM: BOX BOUNDS pp pp ff\n0 0.02\n0 0.01\n-0.01 0.05\n"
                                "ITEM: ATOMS id type xs ys zs vx vy vz diameter density\n"
                                "1 1 0.5 0.5 0.25 1 0 0 0.005 2500\n2 1 0.25 0.5 0.5 2 0 0 0.005 2500\n");
  // LAMMPS writes UNITS and TIME before TIMESTEP (dump_modify units/time yes); accepted after it too.
  const fs::path g = write_temp("scaled2.dump",
                                "ITEM: TIMESTEP\n5\nITEM: UNITS\nsi\nITEM: TIME\n0.01\nITEM: NUMBER OF ATOMS\n2\n"
                                "ITEM: BOX BOUNDS pp pp ff\n0 0.02\n0 0.01\n-0.01 0.05\n"
                                "ITEM: ATOMS id type xs ys zs vx vy vz diameter density\n"
                                "1 1 0.5 0.5 0.25 1 0 0 0.005 2500\n2 1 0.25 0.5 0.5 2 0 0 0.005 2500\n");
  EXPECT_EQ(atom_error(f), "(no error)");
  EXPECT_EQ(atom_error(g), "(no error)");
  AtomDumpReader r(g);
  AtomFrame fr;
  ASSERT_TRUE(r.next(fr));
  EXPECT_DOUBLE_EQ(fr.x[0], 0.01);
  EXPECT_DOUBLE_EQ(fr.z[0], -0.01 + 0.25 * 0.06);
  EXPECT_DOUBLE_EQ(fr.radius[0], 0.0025);
  ImportSettings s;
  // No base particles and a flow that does not rest on zlo: the origin cannot be known.
  try {
    import_dumps({g}, {}, s);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("give --z-base Z"), std::string::npos) << e.what();
  }
  s.z_base = -0.01;
  const ImportResult res = import_dumps({g}, {}, s);
  EXPECT_DOUBLE_EQ(res.scales.rho_p, 2500);
  EXPECT_DOUBLE_EQ(res.z_base, -0.01);
  EXPECT_NEAR(res.scales.d, 0.005, 1e-15);
}

TEST(FieldsDump, FlatWallDumpTakesTheBoxBottomAsTheBase) {
  // A flat-base dump without base particles whose lowest particle rests on zlo (overlap 1e-5 d):
  // the box's zlo is the base surface.
  const fs::path f = write_temp("flatwall.dump",
                                "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n2\n"
                                "ITEM: BOX BOUNDS pp pp fm\n0 0.02\n0 0.01\n0 0.05\n"
                                "ITEM: ATOMS id type x y z vx vy vz radius density\n"
                                "1 1 0.01 0.005 0.00249995 1 0 0 0.0025 2500\n"
                                "2 1 0.01 0.005 0.0075 2 0 0 0.0025 2500\n");
  const ImportResult res = import_dumps({f}, {}, ImportSettings{});
  EXPECT_DOUBLE_EQ(res.z_base, 0.0);
}

TEST(FieldsDump, ContactColumnsFromTheCommandLine) {
  const ContactColumns c = parse_contact_columns("#1,#2,#4,#5,#6");
  EXPECT_EQ(c.id1, "#1");
  EXPECT_EQ(c.id2, "#2");
  EXPECT_EQ(c.fx, "#4");
  EXPECT_EQ(c.fy, "#5");
  EXPECT_EQ(c.fz, "#6");
  EXPECT_TRUE(c.force_on_first);
  const ContactColumns n = parse_contact_columns("patom1,patom2,fx,fy,fz");
  EXPECT_EQ(n.id1, "patom1");
  EXPECT_EQ(n.fz, "fz");
  // Each refusal names the whole option value and the bad entry.
  const auto message = [](const std::string& spec) {
    try {
      parse_contact_columns(spec);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("#1,#2,#4").find("'#1,#2,#4': 3 entries; expected five"), std::string::npos);
  EXPECT_NE(message("#1,#2,,#5,#6").find("entry '' is not"), std::string::npos);
  EXPECT_NE(message("#1,#2,#0,#5,#6").find("entry '#0' is not"), std::string::npos);
  EXPECT_NE(message("#1,#2,#x,#5,#6").find("entry '#x' is not"), std::string::npos);
  EXPECT_NE(message("#1,#2,#4,#5,#6,#7").find("6 entries"), std::string::npos);
}
