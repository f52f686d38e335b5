#pragma once
// Writers: the time series CSV and LAMMPS-dump snapshots (OVITO and ParaView open them).
#include <fstream>
#include <string>

#include "basalt/dem/engine.hpp"

namespace basalt::dem {

/// series.csv: `#` comment lines, then `t,kinetic_energy,z_com,mass_flux` (SI; mass_flux is
/// sum m v_x / (L W) in kg/(m s)).
class SeriesWriter {
 public:
  SeriesWriter() = default;
  /// comment: lines written first, each prefixed with "# ".
  SeriesWriter(const std::string& path, const std::string& comment);
  bool is_open() const { return out_.is_open(); }
  void write(const Engine& e);
  void write_row(double t, double ke, double z_com, double flux);

 private:
  std::ofstream out_;
};

/// Append one frame `ITEM: ATOMS id type x y z vx vy vz radius` (type 1 flow, 2 base; base ids
/// follow the flow ids) to a LAMMPS text dump.
void append_lammps_dump(const std::string& path, const Engine& e, bool include_base = true);

}  // namespace basalt::dem
