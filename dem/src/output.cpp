#include "basalt/dem/output.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace basalt::dem {

SeriesWriter::SeriesWriter(const std::string& path, const std::string& comment, const char* columns)
    : out_(path) {
  if (!out_) throw std::runtime_error("cannot write " + path);
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) out_ << "# " << line << '\n';
  out_ << columns << '\n';
  out_.precision(10);
}

SeriesWriter SeriesWriter::continue_after(const std::string& path, const std::string& comment,
                                          double t_resume, const char* columns) {
  std::ifstream in(path);
  if (!in) return SeriesWriter(path, comment, columns);
  // Keep the rows the resumed run will not write again (t <= t_resume); rows written after the
  // checkpoint by the interrupted run are dropped, since the resumed run repeats those steps.
  std::string kept, line;
  bool header = false;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (line[0] == '#' || line.rfind("t,", 0) == 0) {
      header = header || line[0] == 't';
      kept += line + '\n';
      continue;
    }
    double t = 0;
    const auto r = std::from_chars(line.data(), line.data() + line.size(), t);
    if (r.ec != std::errc() || t > t_resume) break;
    kept += line + '\n';
  }
  in.close();
  if (!header) return SeriesWriter(path, comment, columns);
  // Rewrite atomically, then append to it.
  const std::string tmp = path + ".tmp";
  {
    std::ofstream o(tmp, std::ios::trunc);
    o << kept;
    if (!o) throw std::runtime_error("cannot write " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot replace " + path);
  SeriesWriter w;
  w.out_.open(path, std::ios::app);
  if (!w.out_) throw std::runtime_error("cannot append to " + path);
  w.out_.precision(10);
  return w;
}

void slope_bin_sums(std::span<const double> x, std::span<const double> z, std::span<const double> vx,
                    std::span<const double> radius, std::span<const double> mass, double L,
                    std::size_t n_bins, std::vector<double>& out) {
  out.assign(kSlopeSums * n_bins, 0.0);
  const double per_length = static_cast<double>(n_bins) / L;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double xf = x[i] - L * std::floor(x[i] / L);
    const auto k = std::min(n_bins - 1, static_cast<std::size_t>(std::max(0.0, xf * per_length)));
    double* s = &out[kSlopeSums * k];
    s[0] += 4.0 / 3.0 * std::numbers::pi * radius[i] * radius[i] * radius[i];
    s[1] += mass[i];
    s[2] += mass[i] * vx[i];
    s[3] += mass[i] * z[i];
  }
}

void slope_stress_sums(std::span<const ContactRecord> contacts, std::span<const double> x,
                       std::span<const double> z, std::span<const double> vx, std::span<const double> mass,
                       double L, std::size_t n_bins, std::vector<double>& out) {
  out.assign(kSlopeStressSums * n_bins, 0.0);
  const double dx = L / static_cast<double>(n_bins);
  const auto nb = static_cast<long long>(n_bins);
  const auto bin_of = [&](double xi) {
    const double xf = xi - L * std::floor(xi / L);
    return std::min(n_bins - 1, static_cast<std::size_t>(std::max(0.0, xf / dx)));
  };
  for (std::size_t i = 0; i < x.size(); ++i) {
    double* s = &out[kSlopeStressSums * bin_of(x[i])];
    s[3] += mass[i] * vx[i] * vx[i];
    s[4] += mass[i] * z[i];
  }
  for (const ContactRecord& c : contacts) {
    const double xi = x[c.i];
    if (c.kind != ContactKind::flow_flow) {  // the base's force on i (f is the force on i)
      double* s = &out[kSlopeStressSums * bin_of(xi)];
      s[0] += c.f[0];
      s[1] += c.f[2];
      continue;
    }
    // i's centre to j's (the periodic image in contact): branch_i - branch_j
    const double xj = xi + c.branch_i[0] - c.branch_j[0];
    const double lo = std::min(xi, xj), hi = std::max(xi, xj);
    const auto face = static_cast<long long>(std::floor(hi / dx));  // the face at or below hi
    if (!(static_cast<double>(face) * dx > lo)) continue;            // both centres in one bin
    // f is the force on i: the upstream particle pushes the downstream one with f if i is downstream
    const double f_on_downstream = xi > xj ? c.f[0] : -c.f[0];
    out[kSlopeStressSums * static_cast<std::size_t>(((face % nb) + nb) % nb) + 2] += f_on_downstream;
  }
}

SlopeStress slope_stress(const double* s, double bin_area, double W, double rho_p, double d, double g,
                         double cos_theta) {
  const double traction = rho_p * g * d, integrated = traction * d;
  SlopeStress t;
  t.tau_b = s[0] / bin_area / traction;
  t.sigma_b = s[1] / bin_area / traction;
  t.S_face = s[2] / W / integrated;
  t.momentum_flux = s[3] / bin_area / integrated;
  t.S_hydrostatic = g * cos_theta * s[4] / bin_area / integrated;
  return t;
}

SlopeField slope_field(const double* s, double bin_area, double d, double g) {
  SlopeField f;
  if (!(s[1] > 0)) return f;
  f.hold_up = s[0] / bin_area / d;
  f.h = 2.0 * s[3] / s[1] / d;
  f.u_mean = s[2] / s[1] / std::sqrt(g * d);
  f.flux = f.h * f.u_mean;
  return f;
}

void SeriesWriter::write_row(double t, double ke, double z_com, double flux) {
  out_ << t << ',' << ke << ',' << z_com << ',' << flux << '\n';
}

void SeriesWriter::write(const Engine& e) {
  write_row(e.time(), e.kinetic_energy(), e.z_center_of_mass(), e.mass_flux());
  out_.flush();
}

namespace {

// Flow ids are the engine's id + 1 (LAMMPS ids start at 1); base spheres are numbered after
// the largest flow id, in base-layer order. Both snapshot formats use these ids.
std::uint32_t first_base_id(const Engine& e) {
  std::uint32_t maxid = 0;
  for (auto v : e.id()) maxid = std::max(maxid, v + 1);
  return maxid + 1;
}

// Shortest text that reads back as the same double (so a snapshot round-trips exactly).
void append_number(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, static_cast<std::size_t>(r.ptr - buf));
}
void append_number(std::string& out, std::uint64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, static_cast<std::size_t>(r.ptr - buf));
}

// One <DataArray> of n tuples; value(k, c) gives component c of tuple k.
template <class Value>
void append_data_array(std::string& out, const char* type, const char* name, int components,
                       std::size_t n, Value value) {
  out += "        <DataArray type=\"";
  out += type;
  out += '"';
  if (name) {
    out += " Name=\"";
    out += name;
    out += '"';
  }
  if (components > 1) out += " NumberOfComponents=\"" + std::to_string(components) + "\"";
  out += " format=\"ascii\">\n";
  for (std::size_t k = 0; k < n; ++k) {  // one tuple per line
    for (int c = 0; c < components; ++c) {
      if (c) out += ' ';
      append_number(out, value(k, c));
    }
    out += '\n';
  }
  out += "        </DataArray>\n";
}

}  // namespace

std::string lammps_dump_frame(const Engine& e, bool include_base) {
  const auto& b = e.base_layer();
  const std::size_t n = e.size() + (include_base ? b.size() : 0);
  double zlo = b.size() ? b.z[0] - b.radius : 0.0, zhi = zlo + e.material().d;
  for (std::size_t i = 0; i < e.size(); ++i) {
    zlo = std::min(zlo, e.z()[i] - e.radius()[i]);
    zhi = std::max(zhi, e.z()[i] + e.radius()[i]);
  }
  std::string out;
  char line[512];
  auto put = [&](int len) { out.append(line, static_cast<std::size_t>(std::max(0, len))); };
  put(std::snprintf(line, sizeof line, "ITEM: TIMESTEP\n%llu\nITEM: NUMBER OF ATOMS\n%zu\n",
                    static_cast<unsigned long long>(e.step_count()), n));
  put(std::snprintf(line, sizeof line, "ITEM: BOX BOUNDS pp pp ff\n0 %.10g\n0 %.10g\n%.10g %.10g\n",
                    e.L(), e.W(), zlo, zhi));
  out += "ITEM: ATOMS id type x y z vx vy vz radius\n";
  for (std::size_t i = 0; i < e.size(); ++i)
    put(std::snprintf(line, sizeof line, "%u 1 %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n", e.id()[i] + 1,
                      e.x()[i], e.y()[i], e.z()[i], e.vx()[i], e.vy()[i], e.vz()[i], e.radius()[i]));
  if (include_base) {
    const std::uint32_t id0 = first_base_id(e);
    for (std::size_t k = 0; k < b.size(); ++k)
      put(std::snprintf(line, sizeof line, "%zu 2 %.9g %.9g %.9g 0 0 0 %.9g\n", id0 + k, b.x[k],
                        b.y[k], b.z[k], b.radius));
  }
  return out;
}

void append_lammps_dump(const std::string& path, const Engine& e, bool include_base) {
  std::ofstream f(path, std::ios::app);
  if (!f) throw std::runtime_error("cannot write " + path);
  f << lammps_dump_frame(e, include_base);
  if (!f) throw std::runtime_error("cannot write " + path);
}

std::string vtu_snapshot(const Engine& e, bool include_base) {
  const auto& b = e.base_layer();
  const std::size_t nf = e.size(), n = nf + (include_base ? b.size() : 0);
  const std::uint32_t id0 = first_base_id(e);
  const double base_mass = e.material().density * 4.0 / 3.0 * std::numbers::pi * b.radius * b.radius * b.radius;
  // Point k is flow particle k, then base sphere k - nf. A 3-vector column: the flow arrays,
  // then the base arrays (none: the fixed base does not move).
  struct Columns {
    std::span<const double> flow[3], base[3];
  };
  auto column3 = [nf](Columns c) {
    return [c, nf](std::size_t k, int comp) {
      if (k < nf) return c.flow[comp][k];
      return c.base[comp].empty() ? 0.0 : c.base[comp][k - nf];
    };
  };
  std::string out;
  out.reserve(n * 200 + 1024);
  out += "<?xml version=\"1.0\"?>\n"
         "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
         "  <UnstructuredGrid>\n"
         "    <FieldData>\n"
         "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">";
  append_number(out, e.time());
  out += "</DataArray>\n"
         "      <DataArray type=\"UInt64\" Name=\"step\" NumberOfTuples=\"1\" format=\"ascii\">";
  append_number(out, static_cast<std::uint64_t>(e.step_count()));
  out += "</DataArray>\n    </FieldData>\n";
  out += "    <Piece NumberOfPoints=\"" + std::to_string(n) + "\" NumberOfCells=\"" + std::to_string(n) + "\">\n";
  out += "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n";
  append_data_array(out, "UInt32", "id", 1, n, [&](std::size_t k, int) {
    return static_cast<std::uint64_t>(k < nf ? e.id()[k] + 1 : id0 + (k - nf));
  });
  append_data_array(out, "UInt8", "type", 1, n, [&](std::size_t k, int) { return std::uint64_t{k < nf ? 1u : 2u}; });
  append_data_array(out, "Float64", "radius", 1, n, [&](std::size_t k, int) { return k < nf ? e.radius()[k] : b.radius; });
  append_data_array(out, "Float64", "mass", 1, n, [&](std::size_t k, int) { return k < nf ? e.mass()[k] : base_mass; });
  append_data_array(out, "Float64", "velocity", 3, n, column3({{e.vx(), e.vy(), e.vz()}, {}}));
  append_data_array(out, "Float64", "angular_velocity", 3, n, column3({{e.wx(), e.wy(), e.wz()}, {}}));
  out += "      </PointData>\n      <Points>\n";
  append_data_array(out, "Float64", nullptr, 3, n, column3({{e.x(), e.y(), e.z()}, {b.x, b.y, b.z}}));
  out += "      </Points>\n      <Cells>\n";
  // one VTK_VERTEX (type 1) per point
  append_data_array(out, "Int64", "connectivity", 1, n, [](std::size_t k, int) { return std::uint64_t{k}; });
  append_data_array(out, "Int64", "offsets", 1, n, [](std::size_t k, int) { return std::uint64_t{k + 1}; });
  append_data_array(out, "UInt8", "types", 1, n, [](std::size_t, int) { return std::uint64_t{1}; });
  out += "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  return out;
}

std::string pvd_collection(std::span<const SnapshotEntry> entries) {
  std::string out =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      "  <Collection>\n";
  for (const auto& s : entries) {
    out += "    <DataSet timestep=\"";
    append_number(out, s.t);
    out += "\" group=\"\" part=\"0\" file=\"" + s.file + "\"/>\n";
  }
  out += "  </Collection>\n</VTKFile>\n";
  return out;
}

}  // namespace basalt::dem
