#pragma once
// Writers: the time series CSV and particle snapshots, as VTK XML unstructured grids (ParaView)
// or LAMMPS text dumps (OVITO), with a ParaView collection file listing the VTU series.
#include <cstdint>
#include <fstream>
#include <span>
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
  /// For a resumed run: keep the rows of an existing series up to t_resume and append after
  /// them (a missing or headerless file is started afresh with `comment`).
  static SeriesWriter continue_after(const std::string& path, const std::string& comment,
                                     double t_resume);
  bool is_open() const { return out_.is_open(); }
  void write(const Engine& e);
  void write_row(double t, double ke, double z_com, double flux);
  /// Hands the buffered rows to the operating system (a process killed later keeps them).
  void flush() {
    if (out_.is_open()) out_.flush();
  }

 private:
  std::ofstream out_;
};

/// Append one frame `ITEM: ATOMS id type x y z vx vy vz radius` (type 1 flow, 2 base; base ids
/// follow the flow ids) to a LAMMPS text dump.
void append_lammps_dump(const std::string& path, const Engine& e, bool include_base = true);
/// The same frame as text (one snapshot file per frame).
std::string lammps_dump_frame(const Engine& e, bool include_base = true);

/// One snapshot as a VTK XML UnstructuredGrid (ascii), one VTK_VERTEX cell per particle: flow
/// particles, then (include_base) the fixed base spheres. Points are the centres; point data
/// `id` (the LAMMPS dump's ids: flow id + 1, base ids following), `type` (1 flow, 2 base),
/// `radius` (m), `mass` (kg; a base sphere's is that of a flow-material sphere of its size,
/// it is never integrated), `velocity` and `angular_velocity` (3 components; 0 for the base);
/// field data `TimeValue` (s, which ParaView reads as the time) and `step`. Numbers are
/// written in the shortest form that reads back as the same double.
std::string vtu_snapshot(const Engine& e, bool include_base = true);

/// Snapshot file formats: VTK XML unstructured grid (ParaView) or LAMMPS text dump (OVITO).
enum class SnapshotFormat : std::uint8_t { vtu, lammps };

/// A snapshot file written by Simulation: its step, simulated time and file name (relative
/// to the snapshot directory).
struct SnapshotEntry {
  std::uint64_t step = 0;
  double t = 0;
  std::string file;
};
/// A ParaView collection (.pvd) listing the files with their times, in the order given.
std::string pvd_collection(std::span<const SnapshotEntry> entries);

}  // namespace basalt::dem
