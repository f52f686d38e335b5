#include "basalt/dem/output.hpp"

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace basalt::dem {

SeriesWriter::SeriesWriter(const std::string& path, const std::string& comment) : out_(path) {
  if (!out_) throw std::runtime_error("cannot write " + path);
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) out_ << "# " << line << '\n';
  out_ << "t,kinetic_energy,z_com,mass_flux\n";
  out_.precision(10);
}

void SeriesWriter::write_row(double t, double ke, double z_com, double flux) {
  out_ << t << ',' << ke << ',' << z_com << ',' << flux << '\n';
}

void SeriesWriter::write(const Engine& e) {
  write_row(e.time(), e.kinetic_energy(), e.z_center_of_mass(), e.mass_flux());
  out_.flush();
}

void append_lammps_dump(const std::string& path, const Engine& e, bool include_base) {
  std::FILE* f = std::fopen(path.c_str(), "a");
  if (!f) throw std::runtime_error("cannot write " + path);
  const auto& b = e.base_layer();
  const std::size_t n = e.size() + (include_base ? b.size() : 0);
  double zlo = b.size() ? b.z[0] - b.radius : 0.0, zhi = zlo + e.material().d;
  for (std::size_t i = 0; i < e.size(); ++i) {
    zlo = std::min(zlo, e.z()[i] - e.radius()[i]);
    zhi = std::max(zhi, e.z()[i] + e.radius()[i]);
  }
  std::fprintf(f, "ITEM: TIMESTEP\n%llu\nITEM: NUMBER OF ATOMS\n%zu\n",
               static_cast<unsigned long long>(e.step_count()), n);
  std::fprintf(f, "ITEM: BOX BOUNDS pp pp ff\n0 %.10g\n0 %.10g\n%.10g %.10g\n", e.L(), e.W(), zlo, zhi);
  std::fprintf(f, "ITEM: ATOMS id type x y z vx vy vz radius\n");
  for (std::size_t i = 0; i < e.size(); ++i)
    std::fprintf(f, "%u 1 %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n", e.id()[i] + 1, e.x()[i], e.y()[i],
                 e.z()[i], e.vx()[i], e.vy()[i], e.vz()[i], e.radius()[i]);
  if (include_base) {
    std::uint32_t maxid = 0;
    for (auto v : e.id()) maxid = std::max(maxid, v + 1);
    for (std::size_t k = 0; k < b.size(); ++k)
      std::fprintf(f, "%zu 2 %.9g %.9g %.9g 0 0 0 %.9g\n", maxid + 1 + k, b.x[k], b.y[k], b.z[k], b.radius);
  }
  std::fclose(f);
}

}  // namespace basalt::dem
