// Readers of LAMMPS / LIGGGHTS text dumps and the import of a set of dumps into a time-averaged
// profile (what `basalt import` calls). Formats and column conventions: docs/coarse-graining-dumps.md,
// "Reading LAMMPS and LIGGGHTS dumps".
//
//  * particles: `dump custom` with the columns id type, a position (x y z, xu yu zu or the
//    scaled xs ys zs), vx vy vz and radius (or diameter), in any order (the ITEM: ATOMS header
//    names them); optional mass or density; other columns are ignored. Orthogonal boxes only.
//  * contacts: `dump local` with (by default) columns named id1 id2 fx fy fz, the force on id1
//    from id2; an id2 <= 0 marks a contact of id1 with the flat wall. Any column can be named
//    by position instead ("#3" = third column), e.g. for LIGGGHTS's c_name[k] columns.
// Frames are read one at a time; a malformed dump throws DumpFormatError naming file and line.
#pragma once

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "basalt/coupling/coarse_grain.hpp"

namespace basalt::coupling {

class DumpFormatError : public std::runtime_error {
 public:
  DumpFormatError(const std::filesystem::path& file, std::size_t line, const std::string& what);
  const std::filesystem::path& file() const { return file_; }
  std::size_t line() const { return line_; }

 private:
  std::filesystem::path file_;
  std::size_t line_;
};

struct DumpBox {
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  std::string boundary[3];  // LAMMPS flags per axis, e.g. "pp", "ff", "fm"
  bool periodic(int axis) const { return boundary[axis] == "pp"; }
  double length(int axis) const { return hi[axis] - lo[axis]; }
};

struct AtomFrame {
  long long timestep = 0;
  DumpBox box;
  std::vector<long long> id;
  std::vector<int> type;
  std::vector<double> x, y, z, vx, vy, vz, radius;
  std::vector<double> mass, density;  // empty when the dump has no such column
  std::size_t size() const { return id.size(); }
};

class AtomDumpReader {
 public:
  explicit AtomDumpReader(const std::filesystem::path& file);
  ~AtomDumpReader();
  // Reads the next frame; false at the end of the file.
  bool next(AtomFrame& frame);
  const std::filesystem::path& file() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct ContactColumns {
  std::string id1 = "id1", id2 = "id2", fx = "fx", fy = "fy", fz = "fz";
  bool force_on_first = true;  // false: the columns hold the force on id2 from id1
};

// "id1,id2,fx,fy,fz": five comma-separated column names or positions ("#k", k >= 1), as given
// to `basalt import --contact-columns`. Throws std::invalid_argument naming the bad entry.
ContactColumns parse_contact_columns(const std::string& spec);

struct ContactFrame {
  long long timestep = 0;
  std::vector<long long> id1, id2;
  std::vector<double> fx, fy, fz;  // force on id1 from id2 (after force_on_first is applied)
  std::vector<std::size_t> line;   // line of each entry in the file, for error messages
  std::size_t size() const { return id1.size(); }
};

class ContactDumpReader {
 public:
  ContactDumpReader(const std::filesystem::path& file, ContactColumns columns = {});
  ~ContactDumpReader();
  bool next(ContactFrame& frame);
  const std::filesystem::path& file() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct ImportSettings {
  std::vector<int> flow_types;  // empty: every type that is not a base type
  std::vector<int> base_types;  // fixed base particles (used for z = 0 and base contacts)
  // Height of the apparent base surface in dump coordinates; unset: mean centre height of the
  // base particles plus their mean radius (paper: centres at -d_b/2), or the box's zlo when
  // the dump has no base particles (a flat wall at the bottom of the box).
  std::optional<double> z_base;
  double rho_p = 0;  // particle density when the dump has neither mass nor density (SI)
  double g = 9.81;
  long long first_timestep = std::numeric_limits<long long>::min();  // steady window
  long long last_timestep = std::numeric_limits<long long>::max();
  std::size_t stride = 1;  // use every stride-th frame of the window
  CoarseGrainSettings coarse_graining;
  ContactColumns contact_columns;
};

struct ImportResult {
  CoarseGrainedProfile cg;
  Scales scales;           // d from the mean flow radius, rho_p from mass/density/settings
  Box box;
  double z_base = 0;       // dump z of the apparent base surface
  std::size_t frames = 0;  // frames averaged
  std::size_t n_flow = 0, n_base = 0;  // in the first frame used
  long long first_timestep = 0, last_timestep = 0;
  std::vector<std::string> warnings;
};

// Frames of the atom dumps (in the order given, skipping repeated or decreasing timesteps)
// within the window are coarse-grained; with contact dumps, each frame's contacts are those of
// the contact frame with the same timestep (a missing one is an error).
ImportResult import_dumps(const std::vector<std::filesystem::path>& atom_dumps,
                          const std::vector<std::filesystem::path>& contact_dumps,
                          const ImportSettings& settings);

}  // namespace basalt::coupling
