// R_a by periodic Delaunay triangulation (paper section 2.2). The only CGAL translation unit.
#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Periodic_2_Delaunay_triangulation_2.h>
#include <CGAL/Periodic_2_Delaunay_triangulation_traits_2.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "basalt/dem/base.hpp"

namespace basalt::dem {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using PTraits = CGAL::Periodic_2_Delaunay_triangulation_traits_2<Kernel>;
using PDT = CGAL::Periodic_2_Delaunay_triangulation_2<PTraits>;
using DT = CGAL::Delaunay_triangulation_2<Kernel>;

double triangle_area(const Kernel::Point_2& a, const Kernel::Point_2& b, const Kernel::Point_2& c) {
  return 0.5 * std::abs((b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y()));
}

// CGAL's periodic 2D triangulation needs a square domain. A box with L/W = p/q (small integers)
// is tiled q x p times into a square; the tiled set has the same triangles, each repeated p*q
// times, so the mean and standard deviation are unchanged.
bool square_tiling(double L, double W, int& tiles_x, int& tiles_y) {
  for (int ty = 1; ty <= 12; ++ty)
    for (int tx = 1; tx <= 12; ++tx)
      if (std::abs(tx * L - ty * W) <= 1e-12 * std::max(L, W)) {
        tiles_x = tx;
        tiles_y = ty;
        return true;
      }
  return false;
}

void accumulate(double area, double A_m, std::vector<double>& values) { values.push_back(area / A_m); }

}  // namespace

RoughnessStats measure_roughness(const BaseLayer& base, double L, double W, double d_flow,
                                 RoughnessMethod method) {
  if (base.size() < 3) throw std::invalid_argument("measure_roughness: fewer than 3 base spheres");
  const double d_b = 2.0 * base.radius;
  const double r = d_flow / d_b;
  const double A_m = geometry::trap_area_over_db2(r) * d_b * d_b;
  RoughnessStats out;
  std::vector<double> values;
  int tx = 1, ty = 1;
  bool done = false;
  if (method != RoughnessMethod::images_3x3 && square_tiling(L, W, tx, ty)) {
    const double side = tx * L;
    PDT pdt(PDT::Iso_rectangle(0.0, 0.0, side, side));
    std::vector<Kernel::Point_2> pts;
    pts.reserve(base.size() * static_cast<std::size_t>(tx * ty));
    for (int a = 0; a < tx; ++a)
      for (int b = 0; b < ty; ++b)
        for (std::size_t i = 0; i < base.size(); ++i) {
          double px = std::fmod(base.x[i], L), py = std::fmod(base.y[i], W);
          if (px < 0) px += L;
          if (py < 0) py += W;
          pts.emplace_back(px + a * L, py + b * W);
        }
    pdt.insert(pts.begin(), pts.end(), true);
    if (pdt.is_triangulation_in_1_sheet()) {
      pdt.convert_to_1_sheeted_covering();
      for (auto it = pdt.periodic_triangles_begin(PDT::STORED);
           it != pdt.periodic_triangles_end(PDT::STORED); ++it) {
        const auto tri = pdt.triangle(*it);
        accumulate(triangle_area(tri[0], tri[1], tri[2]), A_m, values);
      }
      out.method = "periodic_delaunay";
      done = true;
    }
  }
  if (!done && method == RoughnessMethod::periodic) {
    throw std::invalid_argument("measure_roughness: the box does not tile a square (CGAL's periodic "
                                "triangulation needs one) or the points do not give a 1-sheeted cover");
  }
  if (!done) {
    // Fallback for boxes without a square tiling (or too few points for a 1-sheeted cover):
    // plain Delaunay of the 3x3 periodic images; a triangle belongs to the box when its
    // centroid does, which counts each periodic triangle exactly once.
    std::vector<Kernel::Point_2> pts;
    for (int a = -1; a <= 1; ++a)
      for (int b = -1; b <= 1; ++b)
        for (std::size_t i = 0; i < base.size(); ++i)
          pts.emplace_back(base.x[i] + a * L, base.y[i] + b * W);
    DT dt(pts.begin(), pts.end());
    values.clear();
    for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f) {
      const auto& p0 = f->vertex(0)->point();
      const auto& p1 = f->vertex(1)->point();
      const auto& p2 = f->vertex(2)->point();
      const double cx = (p0.x() + p1.x() + p2.x()) / 3.0, cy = (p0.y() + p1.y() + p2.y()) / 3.0;
      if (cx < 0.0 || cx >= L || cy < 0.0 || cy >= W) continue;
      accumulate(triangle_area(p0, p1, p2), A_m, values);
    }
    out.method = "delaunay_3x3_images";
  }
  // two-pass mean and standard deviation (a lattice's std must come out ~1e-16, not 1e-8)
  const double n = static_cast<double>(values.size());
  double sum = 0;
  for (double v : values) sum += v;
  out.mean = sum / n;
  double ss = 0;
  for (double v : values) ss += (v - out.mean) * (v - out.mean);
  out.stddev = std::sqrt(ss / n);
  out.triangles = values.size();
  if (out.method == "periodic_delaunay") out.triangles /= static_cast<std::size_t>(tx * ty);
  return out;
}

}  // namespace basalt::dem
