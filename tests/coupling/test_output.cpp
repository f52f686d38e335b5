// Output files: the schema of docs/user-guide.md ("Outputs") and atomic writes.
#include <unistd.h>  // getpid: temporary names unique to this process
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "basalt/coupling/output.hpp"
#include "basalt/coupling/profile_reader.hpp"

using namespace basalt;
namespace fs = std::filesystem;

namespace {
continuum::Profile two_points() {
  continuum::Profile p;
  p.resize(2);
  p.z = {0.5, 1.5};
  p.phi = {0.5, 0.55};
  p.u = {1.0, 2.0};
  p.gammadot = {1.0, 1.0};
  p.T = {0.3, 0.2};
  p.P = {2.0, 1.0};
  p.tau = {0.9, 0.45};
  p.mu = {0.45, 0.45};
  p.I = {std::nan(""), 0.7};
  return p;
}
std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}
}  // namespace

TEST(ProfileCsv, HeaderCommentsThenColumnsInSchemaOrder) {
  const auto text = coupling::profile_csv({"default", "local", "cases/default.toml"}, two_points());
  std::istringstream in(text);
  std::string line, header;
  int comments = 0;
  while (std::getline(in, line) && line.rfind("#", 0) == 0) ++comments;
  header = line;
  EXPECT_GE(comments, 4);
  EXPECT_EQ(header, "z_over_d,phi,u,gammadot,T,P,tau,mu,I");
  EXPECT_NE(text.find("# model: local"), std::string::npos);
  EXPECT_NE(text.find("# case: default"), std::string::npos);
  EXPECT_NE(text.find("# code: basalt " + coupling::code_version()), std::string::npos);
  std::getline(in, line);
  // an undefined value is an empty field, never "nan"
  EXPECT_EQ(line, "0.5,0.5,1,1,0.3,2,0.9,0.45,");
}

TEST(ProfileCsv, UndefinedValuesAreEmptyFieldsAndReadBackAsUndefined) {
  // mu and I where P = 0, or an infinite value: written as empty fields, read back as NaN, and
  // no "nan"/"inf" token anywhere in the file.
  continuum::Profile p = two_points();  // its I[0] is NaN
  p.P[1] = 0.0;  // the free surface
  p.tau[1] = 0.0;
  p.mu[1] = std::numeric_limits<double>::quiet_NaN();
  p.I[1] = std::numeric_limits<double>::infinity();
  const auto text = coupling::profile_csv({"c", "local", "src"}, p);
  EXPECT_EQ(text.find("nan"), std::string::npos);
  EXPECT_EQ(text.find("inf"), std::string::npos);
  const auto dir = fs::temp_directory_path() / ("basalt_undefined_fields_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  coupling::write_file_atomically(dir / "profile.csv", text);
  const auto back = coupling::read_profile_csv(dir / "profile.csv").profile;
  fs::remove_all(dir);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_DOUBLE_EQ(back.mu[0], 0.45);
  EXPECT_TRUE(std::isnan(back.mu[1]));
  EXPECT_TRUE(std::isnan(back.I[0]));
  EXPECT_TRUE(std::isnan(back.I[1]));
  EXPECT_DOUBLE_EQ(back.u[1], 2.0);
}

TEST(ProfileCsv, ErrorColumnsFollowEachQuantity) {
  coupling::ProfileErrors e;
  e.phi = e.u = e.gammadot = e.T = e.P = e.tau = e.mu = e.I = {0.01, 0.02};
  const auto text = coupling::profile_csv({"c", "dem", "run"}, two_points(), &e);
  EXPECT_NE(text.find("z_over_d,phi,phi_err,u,u_err,gammadot,gammadot_err,T,T_err,P,P_err,tau,"
                      "tau_err,mu,mu_err,I,I_err\n"),
            std::string::npos);
}

TEST(JsonObject, WritesNullForNonFiniteAndEscapesStrings) {
  coupling::JsonObject j;
  j.set("a", 1.5).set("b", std::nan("")).set("s", std::string("x\"y")).set("t", true).set("n", 3LL);
  j.set("a", 2.0);  // replacing keeps one entry
  EXPECT_EQ(j.str(), "{\n  \"a\": 2,\n  \"b\": null,\n  \"s\": \"x\\\"y\",\n  \"t\": true,\n  \"n\": 3\n}\n");
}

TEST(AtomicWrite, ReplacesTheFileWholeAndLeavesNoTemporary) {
  const fs::path dir = fs::temp_directory_path() / ("basalt_atomic_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const fs::path f = dir / "sub" / "out.txt";
  coupling::write_file_atomically(f, "first\n");
  coupling::write_file_atomically(f, "second\n");
  EXPECT_EQ(slurp(f), "second\n");
  int files = 0;
  for (const auto& e : fs::directory_iterator(f.parent_path())) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  EXPECT_THROW(coupling::write_file_atomically("/proc/basalt_cannot_write/x", "x"), std::exception);
  fs::remove_all(dir);
}

// A full disk: the write fails with the system's reason, the old file stays, and no temporary
// file is left. Needs a small tmpfs (root); skipped where it cannot be mounted.
TEST(Output, AtomicWriteOnAFullDiskKeepsTheOldFileAndSaysWhy) {
  const fs::path mnt = fs::temp_directory_path() / ("basalt_full_" + std::to_string(::getpid()));
  fs::create_directories(mnt);
  const std::string cmd = "mount -t tmpfs -o size=16k tmpfs " + mnt.string() + " 2>/dev/null";
  if (std::system(cmd.c_str()) != 0) {
    fs::remove(mnt);
    GTEST_SKIP() << "cannot mount a small tmpfs here (needs root)";
  }
  coupling::write_file_atomically(mnt / "a.csv", "old\n");
  try {
    coupling::write_file_atomically(mnt / "a.csv", std::string(64 * 1024, 'x'));
    ADD_FAILURE() << "64 kB written to a 16 kB file system";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("No space left on device"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("a.csv"), std::string::npos) << e.what();
  }
  {
    std::ifstream in(mnt / "a.csv");
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line, "old");
  }
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& f : fs::directory_iterator(mnt)) ++files;
  EXPECT_EQ(files, 1u) << "a temporary file was left";
  EXPECT_EQ(std::system(("umount " + mnt.string()).c_str()), 0);
  std::error_code ec;
  fs::remove(mnt, ec);
}
