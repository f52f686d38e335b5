#pragma once
// Writers: the time series CSV and particle snapshots, as VTK XML unstructured grids (ParaView)
// or LAMMPS text dumps (OVITO), with a ParaView collection file listing the VTU series.
#include <cstdint>
#include <fstream>
#include <span>
#include <string>
#include <vector>

#include "basalt/dem/engine.hpp"

namespace basalt::dem {

/// series.csv: `#` comment lines, then `t,kinetic_energy,z_com,mass_flux` (SI; mass_flux is
/// sum m v_x / (L W) in kg/(m s)).
class SeriesWriter {
 public:
  static constexpr const char* kSeriesColumns = "t,kinetic_energy,z_com,mass_flux";
  SeriesWriter() = default;
  /// comment: lines written first, each prefixed with "# "; then the column line.
  SeriesWriter(const std::string& path, const std::string& comment, const char* columns = kSeriesColumns);
  /// For a resumed run: keep the rows of an existing file up to t_resume (rows start with t)
  /// and append after them (a missing or headerless file is started afresh with `comment`).
  static SeriesWriter continue_after(const std::string& path, const std::string& comment,
                                     double t_resume, const char* columns = kSeriesColumns);
  bool is_open() const { return out_.is_open(); }
  void write(const Engine& e);
  void write_row(double t, double ke, double z_com, double flux);
  /// Rows of another schema (fields.csv): written as given, then flushed.
  void write_rows(const std::string& rows) {
    out_ << rows;
    out_.flush();
  }
  /// Hands the buffered rows to the operating system (a process killed later keeps them).
  void flush() {
    if (out_.is_open()) out_.flush();
  }

 private:
  std::ofstream out_;
};

/// Depth-averaged fields along the slope (docs/dem-protocols.md, "Scenes along the slope"): the flow
/// particles' sums in n_bins equal bins of x over [0, L) (positions folded into the box), four
/// per bin in this order: volume, mass, x-momentum, mass times height. `out` is resized to
/// 4 n_bins.
inline constexpr std::size_t kSlopeSums = 4;
void slope_bin_sums(std::span<const double> x, std::span<const double> z, std::span<const double> vx,
                    std::span<const double> radius, std::span<const double> mass, double L,
                    std::size_t n_bins, std::vector<double>& out);
/// One bin's fields from its sums (over any number of samples: ratios of sums), in units of d
/// and sqrt(g d): hold-up (particle volume per base area), h = twice the mass centre's height
/// above the base (the depth of a layer of uniform density), u_mean = momentum / mass, and the
/// flux h u_mean; an empty bin is dry (all 0).
struct SlopeField {
  double hold_up = 0, h = 0, u_mean = 0, flux = 0;
};
SlopeField slope_field(const double* sums, double bin_area, double d, double g);
/// fields.csv, the depth-averaged schema of `basalt shallow` (t in sqrt(d/g)), for the DEM.
inline constexpr const char* kFieldsColumns = "t,x_over_d,h_over_d,u_mean,flux,hold_up_over_d";

/// The terms of the depth-averaged x-momentum balance of the flow particles in the same bins
/// (docs/dem-protocols.md, "Stresses along the slope"), from one sample's particles and contact
/// records, five sums per bin in this order:
///  0. sum of the x-forces of the base (lattice spheres and flat wall) on the bin's particles,
///  1. the same in z (the base's normal load),
///  2. sum over flow-flow contacts whose branch crosses the bin's upstream face x = k L/n_bins of
///     the x-force of the upstream particle on the downstream one (compression > 0): W times the
///     depth-integrated contact stress sigma_xx at that face, exactly, so that the contacts'
///     net x-force on bin k is (sum_2[k] - sum_2[k+1]),
///  3. sum of m v_x^2 over the bin's particles (the whole momentum flux carried by them: the
///     velocity profile's and the fluctuations'),
///  4. sum of m z (the hydrostatic depth-integrated pressure is g cos(theta) times it over the
///     bin's base area).
/// Bins are those of slope_bin_sums (centres folded into [0, L)); a branch is at most one
/// particle diameter, so with bins wider than that it crosses at most one face.
inline constexpr std::size_t kSlopeStressSums = 5;
void slope_stress_sums(std::span<const ContactRecord> contacts, std::span<const double> x,
                       std::span<const double> z, std::span<const double> vx, std::span<const double> mass,
                       double L, std::size_t n_bins, std::vector<double>& out);
/// One bin's terms in units of rho_p g d (tractions) and rho_p g d^2 (depth-integrated
/// stresses and fluxes): tau_b and sigma_b, the base's traction on the layer (x and z, per base
/// area; tau_b < 0 resists the flow); S_face, the contact stress sigma_xx integrated over the
/// depth at the bin's upstream face; momentum_flux, the integral over the depth of rho u_x^2
/// (bin average); S_hydrostatic, the integral over the depth of the hydrostatic pressure
/// rho g cos(theta) (weight of the column above) at the bin's mass distribution.
struct SlopeStress {
  double tau_b = 0, sigma_b = 0, S_face = 0, momentum_flux = 0, S_hydrostatic = 0;
};
SlopeStress slope_stress(const double* sums, double bin_area, double W, double rho_p, double d, double g,
                         double cos_theta);
/// fields_stress.csv (t in sqrt(d/g), x of the bin centre in d, the face at x - L/(2 n_bins)).
inline constexpr const char* kFieldsStressColumns = "t,x_over_d,tau_b,sigma_b,S_face,momentum_flux,S_hydrostatic";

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
