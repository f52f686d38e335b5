// The rheometer with walls of wall_shear.hpp: grains sheared between the chute's base (a lattice,
// a random base on its floor, or the flat plane) and the same base turned over as a lid, under
// imposed normal and shear stresses (docs/dem-wall-shear.md).
#include "basalt/dem/wall_shear.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

#include "basalt/dem/base.hpp"
#include "basalt/dem/binary_io.hpp"
#include "basalt/dem/contact_law.hpp"
#include "basalt/dem/engine.hpp"
#include "periodic_image.hpp"
#include "sphere_contact.hpp"

namespace basalt::dem {

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("wall shear: " + what);
}

struct Grains {
  std::vector<double> x, y, z, vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz, r, m, inertia;
  std::vector<double> px, py, pz;  // displacements since the last rebuild, less the affine field k z t
  std::size_t size() const { return x.size(); }
  std::array<std::vector<double>*, 21> columns() {
    return {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &r, &m, &inertia, &px, &py, &pz};
  }
  void resize(std::size_t n) {
    for (auto* v : columns()) v->assign(n, 0.0);
  }
};

// Grain pairs i < j and grain-wall pairs, listed within the skin at the last rebuild, each with
// its tangential history, sorted so that a rebuild carries the histories over by a merge.
struct GrainPairs {
  std::vector<std::uint32_t> i, j;
  std::vector<TangentialHistory> hist;
};
struct WallPairs {
  std::vector<std::uint32_t> i, k;  // grain, wall sphere
  std::vector<TangentialHistory> hist;
};
struct PlanePairs {  // grains within the skin of a wall's plane
  std::vector<std::uint32_t> i;
  std::vector<TangentialHistory> hist;
};

template <class Fresh, class Old>
void carry_histories(Fresh& fresh, const Old& old, const std::vector<std::uint32_t>& old_second,
                     const std::vector<std::uint32_t>& fresh_second) {
  std::size_t o = 0;
  fresh.hist.resize(fresh.i.size());
  for (std::size_t n = 0; n < fresh.i.size(); ++n) {
    const std::uint32_t a = fresh.i[n], b = fresh_second[n];
    while (o < old.i.size() && (old.i[o] < a || (old.i[o] == a && old_second[o] < b))) ++o;
    const bool kept = o < old.i.size() && old.i[o] == a && old_second[o] == b;
    fresh.hist[n] = kept ? old.hist[o] : TangentialHistory{};
  }
}

// The inputs a checkpoint shares with the run that resumes it, by the case file's names: all but
// t_average, which a resumed run may lengthen.
using CheckpointKeys = std::vector<std::pair<std::string, double>>;
CheckpointKeys checkpoint_keys(const Material& m, const BaseSpec& b, const WallShearSpec& s) {
  return {{"particles.d", m.d}, {"particles.size_spread", m.size_spread}, {"particles.density", m.density},
          {"particles.youngs_modulus", m.youngs_modulus}, {"particles.poisson_ratio", m.poisson_ratio},
          {"particles.restitution", m.restitution}, {"particles.friction", m.friction},
          {"base.kind", static_cast<double>(b.kind)}, {"base.size_ratio", b.size_ratio}, {"base.spacing", b.spacing},
          {"base.roughness", b.roughness}, {"base.areal_fraction", b.areal_fraction},
          {"base.wall_friction", b.wall_friction}, {"base.restitution", b.restitution},
          {"base.particle_friction", b.particle_friction}, {"wall_shear.pressure", s.pressure},
          {"wall_shear.gravity_deg", s.gravity_deg}, {"wall_shear.mu", s.friction_ratio},
          {"wall_shear.particles", s.particles}, {"wall_shear.L_over_d", s.L_over_d}, {"wall_shear.W_over_d", s.W_over_d},
          {"wall_shear.insert_fraction", s.insert_fraction}, {"wall_shear.initial_wall_speed", s.initial_wall_speed},
          {"wall_shear.t_hold", s.t_hold}, {"wall_shear.lid_mass_over_grains", s.lid_mass_over_grains},
          {"wall_shear.servo_speed", s.servo_speed}, {"wall_shear.t_develop", s.t_develop},
          {"wall_shear.sample_interval", s.sample_interval}, {"wall_shear.dt", s.dt},
          {"wall_shear.max_impact_speed", s.max_impact_speed}, {"wall_shear.skin_over_d", s.skin_over_d},
          {"wall_shear.seed", static_cast<double>(s.seed)}, {"damping model", static_cast<double>(s.damping)}};
}

constexpr char kCheckpointMagic[] = "basalt wall-shear checkpoint";
constexpr std::uint32_t kCheckpointVersion = 1;

class WallCell {
 public:
  WallCell(const Material& mat, const BaseSpec& base, const WallShearSpec& spec)
      : mat_(mat), spec_(spec), keys_(checkpoint_keys(mat, base, spec)) {
    check(base);
    pair_grain_ = mix_pair(mat, mat.restitution, mat.friction, spec.damping);
    const double mu_wall = base.particle_friction >= 0 ? base.particle_friction : mat.friction;
    pair_wall_ = mix_pair(mat, base.restitution, mu_wall, spec.damping);
    // The walls are the chute's base, built as the chute builds it: a lattice, a random base on
    // the floor it stands on, or the flat plane; the plane under spheres is of their material,
    // alone it has the wall's own friction mu_pw (as in Engine::setup_pair_types).
    FlowSpec box;
    box.L_over_d = spec.L_over_d;
    box.W_over_d = spec.W_over_d;
    ChuteBase chute = build_chute_base(mat, base, box, spec.seed);
    wall_ = std::move(chute.layer);
    L_ = chute.L;
    W_ = chute.W;
    Rb_ = base.kind == BaseKind::flat ? 0.0 : 0.5 * mat.d / base.size_ratio;
    plane_ = chute.flat;
    plane_z_ = chute.wall_z;
    pair_plane_ = wall_.x.empty() ? mix_pair(mat, base.restitution, base.wall_friction, spec.damping) : pair_wall_;
    // a lattice's R_a^i are all equal: its R_a is eq. 2.1's, exactly
    if (base.kind == BaseKind::lattice) {
      const double eps = base.spacing >= 0 ? base.spacing : lattice_spacing_for_roughness(base.roughness, base.size_ratio);
      roughness_ = lattice_roughness(eps, base.size_ratio);
    } else {
      roughness_ = chute.roughness.mean;
    }
    roughness_stddev_ = base.kind == BaseKind::lattice ? 0.0 : chute.roughness.stddev;
    if (spec.gravity_deg >= 0) {
      const double th = spec.gravity_deg * std::numbers::pi / 180.0;
      gravity_[0] = 9.81 * std::sin(th);
      gravity_[2] = -9.81 * std::cos(th);
    }
    insert();
    set_overlap_bounds();
  }

  WallShearResult run(const std::function<void(const WallShearFrame&)>& sample,
                      const std::function<void(double)>& progress, const WallShearCheckpoints& ckpt) {
    WallShearResult res;
    res.L = L_;
    res.W = W_;
    res.wall_sphere_diameter = 2.0 * Rb_;
    res.roughness = roughness_;
    res.roughness_stddev = roughness_stddev_;
    res.mean_diameter = mean_d_;
    res.grain_mass = grain_mass_;
    res.lid_mass = lid_mass_;
    const double dt = spec_.dt;
    const auto steps = static_cast<std::uint64_t>(std::ceil((spec_.t_develop + spec_.t_average) / dt));
    const auto sample_every = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(spec_.sample_interval / dt)));
    std::uint64_t done = 0;  // steps already taken (by the run a checkpoint resumes)
    if (ckpt.resume && !ckpt.path.empty() && std::filesystem::exists(ckpt.path)) {
      done = load_checkpoint(ckpt, steps, res.series);
    } else {
      rebuild();
      forces(false);
    }
    const std::uint64_t ckpt_every =
        ckpt.interval > 0 ? std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(ckpt.interval / dt))) : 0;
    for (std::uint64_t n = done + 1; n <= steps; ++n) {
      const double t = static_cast<double>(n) * dt;
      t_ = t;
      lid_free_ = released();  // for the whole step: both half kicks alike
      kick(dt);
      drift(dt);
      if (needs_rebuild()) rebuild();
      const bool at_sample = n % sample_every == 0;
      const bool keep = at_sample && t >= spec_.t_develop - 0.5 * dt;
      forces(keep && sample);
      kick(dt);
      if (at_sample) {
        const WallShearRow row = measure(t);
        if (!std::isfinite(row.kinetic_energy) || !std::isfinite(U_) || !std::isfinite(Z_))
          throw std::runtime_error("wall shear: the state stopped being finite at t = " + std::to_string(t) + " s");
        res.series.push_back(row);
        if (keep && sample) sample(frame(t));
        if (progress) progress(t);
      }
      const bool stop = stop_requested();
      if (!ckpt.path.empty() && n < steps && (stop || (ckpt_every > 0 && n % ckpt_every == 0)))
        save_checkpoint(ckpt, n, res.series);
      if (stop)
        throw Interrupted("wall shear stopped by signal at t = " + std::to_string(t) + " s" +
                          (ckpt.path.empty() ? std::string(" (no checkpoint)") : "; checkpoint written to " + ckpt.path));
    }
    if (!ckpt.path.empty()) save_checkpoint(ckpt, steps, res.series);  // a longer t_average resumes it
    res.steps = steps;
    res.rebuilds = rebuilds_;
    return res;
  }

 private:
  const Material mat_;
  const WallShearSpec spec_;
  const CheckpointKeys keys_;
  PairParams pair_grain_{}, pair_wall_{}, pair_plane_{};
  BaseLayer wall_;  // the bottom's spheres; the lid's are the same at (x + X, y, Z + Rb)
  double L_ = 0, W_ = 0, Rb_ = 0, roughness_ = 0, roughness_stddev_ = 0;
  bool plane_ = false;  // a plane at z = plane_z_ under the bottom (the lid's at Z - plane_z_)
  double plane_z_ = 0;
  Grains g_;
  GrainPairs grain_pairs_;
  WallPairs bottom_pairs_, lid_pairs_;
  PlanePairs bottom_plane_, lid_plane_;
  double mean_d_ = 0, r_max_ = 0, skin_ = 0, grain_mass_ = 0, lid_mass_ = 0;
  double X_ = 0, Z_ = 0, U_ = 0, Zdot_ = 0;  // the lid
  double lid_force_[3] = {0, 0, 0}, bottom_force_[3] = {0, 0, 0}, max_overlap_ = 0;
  double affine_closing_ = 0, Z_at_rebuild_ = 0, t_ = 0;
  std::uint64_t rebuilds_ = 0;
  bool packed_ = false, lid_free_ = false;
  double gravity_[3] = {0, 0, 0};
  double overlap_bound_[3] = {0.2, 0.2, 0.2};  // grain pairs, grain-wall spheres, grain-plane: at least the chute's 0.2
  std::vector<WallShearContact> contacts_;

  // The state after step n: the grains, the pair lists with their springs, the lid, the rows so
  // far and the caller's state; what the constructor rebuilds from the inputs (walls, draws) is
  // not stored.
  void save_checkpoint(const WallShearCheckpoints& ckpt, std::uint64_t n, const std::vector<WallShearRow>& series) {
    detail::Writer w;
    w.str(kCheckpointMagic);
    w.pod(kCheckpointVersion);
    w.pod(static_cast<std::uint64_t>(keys_.size()));
    for (const auto& [name, value] : keys_) w.str(name), w.pod(value);
    w.pod(n);
    for (auto* v : g_.columns()) w.vec(*v);
    w.vec(grain_pairs_.i), w.vec(grain_pairs_.j), w.vec(grain_pairs_.hist);
    for (const WallPairs* p : {&bottom_pairs_, &lid_pairs_}) w.vec(p->i), w.vec(p->k), w.vec(p->hist);
    for (const PlanePairs* p : {&bottom_plane_, &lid_plane_}) w.vec(p->i), w.vec(p->hist);
    w.pod(X_), w.pod(Z_), w.pod(U_), w.pod(Zdot_);
    for (int a = 0; a < 3; ++a) w.pod(lid_force_[a]);
    for (int a = 0; a < 3; ++a) w.pod(bottom_force_[a]);
    w.pod(max_overlap_);
    w.pod(affine_closing_), w.pod(Z_at_rebuild_), w.pod(rebuilds_), w.pod(packed_);
    w.vec(series);
    w.str(ckpt.save ? ckpt.save() : std::string());
    detail::seal(w);
    detail::write_atomically(ckpt.path, w.buf, "checkpoint");
  }

  // Restores what save_checkpoint stored; returns its step.
  std::uint64_t load_checkpoint(const WallShearCheckpoints& ckpt, std::uint64_t steps, std::vector<WallShearRow>& series) {
    const std::string& path = ckpt.path;
    detail::Reader r = detail::read_checkpoint_file(path);
    {
      detail::Writer magic;
      magic.str(kCheckpointMagic);
      if (r.buf.compare(0, magic.buf.size(), magic.buf) != 0)
        throw std::runtime_error(path + " is not a checkpoint of basalt wall-shear");
      r.pos = magic.buf.size();
    }
    detail::check_seal(r);
    const auto version = r.pod<std::uint32_t>();
    if (version != kCheckpointVersion)
      throw std::runtime_error("checkpoint " + path + " has format version " + std::to_string(version) +
                               "; this basalt reads version " + std::to_string(kCheckpointVersion));
    const auto n_keys = r.pod<std::uint64_t>();
    if (n_keys > r.buf.size()) r.need(r.buf.size() + 1);  // an absurd count: truncated
    CheckpointKeys theirs(n_keys);
    for (auto& [name, value] : theirs) name = r.str(), value = r.pod<double>();
    std::string diff;
    for (const auto& [name, value] : keys_) {
      const auto it = std::find_if(theirs.begin(), theirs.end(), [&](const auto& k) { return k.first == name; });
      if (it == theirs.end() || !(it->second == value || (std::isnan(it->second) && std::isnan(value))))
        diff += (diff.empty() ? "" : ", ") + name + " " + (it == theirs.end() ? "absent" : std::to_string(it->second)) +
                " there, " + std::to_string(value) + " here";
    }
    if (!diff.empty())
      throw std::runtime_error("checkpoint " + path + " belongs to another cell (" + diff +
                               "): a checkpoint resumes only its own case; use another output directory, or remove it "
                               "to start afresh");
    const auto n = r.pod<std::uint64_t>();
    if (n > steps)
      throw std::runtime_error("checkpoint " + path + " is at t = " + std::to_string(static_cast<double>(n) * spec_.dt) +
                               " s, past this case's end, t_develop + t_average = " +
                               std::to_string(static_cast<double>(steps) * spec_.dt) + " s");
    // Behind the checksum, what the next steps index with or divide by is checked, so that even a
    // file written wrong is refused instead of run: the grains' sizes are this case's draws, the
    // state is finite, the lists index grains and wall spheres in the order a rebuild leaves.
    const auto malformed = [&](const std::string& what) {
      throw std::runtime_error("checkpoint " + path + " is malformed (" + what + "): remove it to start afresh");
    };
    const std::vector<double> r0 = g_.r, m0 = g_.m, inertia0 = g_.inertia;
    for (auto* v : g_.columns()) {
      r.vec(*v);
      if (v->size() != static_cast<std::size_t>(spec_.particles)) malformed("a grain column of the wrong length");
      if (!std::all_of(v->begin(), v->end(), [](double x) { return std::isfinite(x); })) malformed("a grain value not finite");
    }
    if (g_.r != r0 || g_.m != m0 || g_.inertia != inertia0) malformed("grains other than this case's draws");
    r.vec(grain_pairs_.i), r.vec(grain_pairs_.j), r.vec(grain_pairs_.hist);
    for (WallPairs* p : {&bottom_pairs_, &lid_pairs_}) r.vec(p->i), r.vec(p->k), r.vec(p->hist);
    for (PlanePairs* p : {&bottom_plane_, &lid_plane_}) r.vec(p->i), r.vec(p->hist);
    const std::size_t N = g_.size();
    const auto ordered = [&](const std::vector<std::uint32_t>& a, const std::vector<std::uint32_t>& b, std::size_t nb,
                             bool grains) {
      for (std::size_t q = 0; q < a.size(); ++q) {
        if (a[q] >= N || b[q] >= nb || (grains && a[q] >= b[q])) return false;
        if (q > 0 && (a[q - 1] > a[q] || (a[q - 1] == a[q] && b[q - 1] >= b[q]))) return false;
      }
      return true;
    };
    const auto finite_springs = [](const std::vector<TangentialHistory>& h) {
      return std::all_of(h.begin(), h.end(), [](const TangentialHistory& e) {
        return std::isfinite(e.xi[0]) && std::isfinite(e.xi[1]) && std::isfinite(e.xi[2]) && std::isfinite(e.k_t);
      });
    };
    if (grain_pairs_.j.size() != grain_pairs_.i.size() || grain_pairs_.hist.size() != grain_pairs_.i.size() ||
        !ordered(grain_pairs_.i, grain_pairs_.j, N, true) || !finite_springs(grain_pairs_.hist))
      malformed("the grain pairs");
    for (const WallPairs* p : {&bottom_pairs_, &lid_pairs_})
      if (p->k.size() != p->i.size() || p->hist.size() != p->i.size() || !ordered(p->i, p->k, wall_.size(), false) ||
          !finite_springs(p->hist))
        malformed("the grain-wall pairs");
    for (const PlanePairs* p : {&bottom_plane_, &lid_plane_}) {
      if (p->hist.size() != p->i.size() || (!plane_ && !p->i.empty()) || !finite_springs(p->hist)) malformed("the plane contacts");
      for (std::size_t q = 0; q < p->i.size(); ++q)
        if (p->i[q] >= N || (q > 0 && p->i[q - 1] >= p->i[q])) malformed("the plane contacts");
    }
    X_ = r.pod<double>(), Z_ = r.pod<double>(), U_ = r.pod<double>(), Zdot_ = r.pod<double>();
    for (int a = 0; a < 3; ++a) lid_force_[a] = r.pod<double>();
    for (int a = 0; a < 3; ++a) bottom_force_[a] = r.pod<double>();
    max_overlap_ = r.pod<double>();
    affine_closing_ = r.pod<double>(), Z_at_rebuild_ = r.pod<double>();
    rebuilds_ = r.pod<std::uint64_t>(), packed_ = r.pod<bool>();
    const double lid[] = {X_, Z_, U_, Zdot_, lid_force_[0], lid_force_[1], lid_force_[2], bottom_force_[0],
                          bottom_force_[1], bottom_force_[2], max_overlap_, affine_closing_, Z_at_rebuild_};
    if (!std::all_of(std::begin(lid), std::end(lid), [](double x) { return std::isfinite(x); })) malformed("the lid's state");
    if (!(X_ >= 0 && X_ < L_ && Z_ > 2.0 * r_max_ && Z_ < 1e3 * spec_.particles * mat_.d)) malformed("the lid's position");
    for (std::size_t i = 0; i < N; ++i)
      if (!(g_.x[i] >= 0 && g_.x[i] < L_ && g_.y[i] >= 0 && g_.y[i] < W_ && g_.z[i] > -4.0 * Rb_ - mat_.d &&
            g_.z[i] < Z_ + 4.0 * Rb_ + mat_.d))
        malformed("a grain outside the cell");
    r.vec(series);
    if (series.size() > n || !std::all_of(series.begin(), series.end(), [](const WallShearRow& w) { return std::isfinite(w.t); }))
      malformed("the rows");
    const std::string caller = r.str();
    if (!r.at_end()) malformed("bytes after its end");
    if (ckpt.restore) ckpt.restore(caller);
    t_ = static_cast<double>(n) * spec_.dt;
    return n;
  }

  double area() const { return L_ * W_; }
  // The lid follows the stresses after t_hold once the grains have carried P (a loose start
  // would let it run away).
  bool released() const { return packed_ && t_ > spec_.t_hold; }

  void check(const BaseSpec& base) const {
    const WallShearSpec& s = spec_;
    require(base.second_from_over_d <= 0, "the walls are one base each (no second stretch)");
    require(s.pressure > 0 && std::isfinite(s.pressure), "pressure must be > 0");
    require(std::isfinite(s.gravity_deg) && s.gravity_deg <= 60, "gravity_deg must be < 0 (none) or in [0, 60]");
    require(s.friction_ratio > 0 && s.friction_ratio < 2, "friction_ratio must be in (0, 2)");
    require(s.particles >= 50 && s.particles <= 200000, "particles = " + std::to_string(s.particles) + " must be in [50, 200000]");
    require(s.insert_fraction > 0 && s.insert_fraction <= 0.35, "insert_fraction must be in (0, 0.35]");
    require(s.initial_wall_speed >= 0 && std::isfinite(s.initial_wall_speed), "initial_wall_speed must be >= 0");
    require(s.lid_mass_over_grains > 0 && s.lid_mass_over_grains <= 100, "lid_mass_over_grains must be in (0, 100]");
    require(s.servo_speed > 0 && std::isfinite(s.servo_speed), "servo_speed must be > 0");
    require(s.t_hold >= 0 && s.t_develop >= s.t_hold, "t_hold must be in [0, t_develop]");
    require(s.t_develop >= 0 && s.t_average > 0 && s.sample_interval > 0 && s.sample_interval <= s.t_average,
            "times: t_develop >= 0, t_average > 0, 0 < sample_interval <= t_average");
    require(s.max_impact_speed > 0 && std::isfinite(s.max_impact_speed), "max_impact_speed must be > 0");
    require(s.dt > 0 && s.skin_over_d > 0 && s.skin_over_d <= 1, "dt > 0 and skin_over_d in (0, 1]");
  }

  void insert() {
    const WallShearSpec& s = spec_;
    const std::size_t N = static_cast<std::size_t>(s.particles);
    g_.resize(N);
    std::mt19937_64 rng(s.seed);
    sphere_contact::DrawnGrains drawn = sphere_contact::draw_grains(mat_, N, rng);
    g_.r = std::move(drawn.R);
    g_.m = std::move(drawn.m);
    g_.inertia = std::move(drawn.inertia);
    const double volume = drawn.volume;
    grain_mass_ = drawn.mass;
    mean_d_ = drawn.mean_diameter;
    r_max_ = 0.5 * mat_.d * (1.0 + mat_.size_spread);
    skin_ = s.skin_over_d * mat_.d;
    lid_mass_ = s.lid_mass_over_grains * grain_mass_;
    require(std::min(L_, W_) > 3.0 * (2.0 * r_max_ + skin_),
            "the box (" + std::to_string(L_ / mat_.d) + " d x " + std::to_string(W_ / mat_.d) +
                " d) must exceed 3 neighbour distances across; make L_over_d and W_over_d larger");
    // the loose start: centres between the walls' surfaces, a radius clear of each
    Z_ = volume / (s.insert_fraction * area()) + 2.0 * r_max_;
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    for (std::size_t i = 0; i < N; ++i) {
      const double ri = g_.r[i];
      for (int attempt = 0;; ++attempt) {
        if (attempt > 100000) throw std::runtime_error("wall shear: could not insert the grains");
        const double p[3] = {L_ * u01(rng), W_ * u01(rng), ri + (Z_ - 2.0 * ri) * u01(rng)};
        bool free = true;
        for (std::size_t k = 0; k < i && free; ++k) {
          const double dx = nearest_image(p[0] - g_.x[k], L_), dy = nearest_image(p[1] - g_.y[k], W_), dz = p[2] - g_.z[k];
          const double rs = ri + g_.r[k];
          free = dx * dx + dy * dy + dz * dz >= rs * rs;
        }
        if (free) {
          g_.x[i] = p[0];
          g_.y[i] = p[1];
          g_.z[i] = p[2];
          break;
        }
      }
    }
    U_ = s.initial_wall_speed;
    for (std::size_t i = 0; i < N; ++i) g_.vx[i] = U_ * g_.z[i] / Z_;  // the linear profile to the lid
  }

  // The chute engine's rule (Engine::overlap_bound): an overlap a head-on impact at the declared
  // speed can make, with the margin for the neighbours pressing on, is not a failure; against a
  // wall sphere the largest grains overlap most.
  void set_overlap_bounds() {
    const double r_lo = 0.5 * mat_.d * (1.0 - mat_.size_spread), v = spec_.max_impact_speed;
    for (double r : {r_lo, r_max_}) {
      const double m = mat_.density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
      const double grain = hertz_peak_overlap(0.5 * m, 0.5 * r, pair_grain_.E_star, v) / r;
      overlap_bound_[0] = std::max(overlap_bound_[0], Engine::kOverlapLoadMargin * grain);
      if (!wall_.x.empty()) {
        const double wall = hertz_peak_overlap(m, r * Rb_ / (r + Rb_), pair_wall_.E_star, v) / std::min(r, Rb_);
        overlap_bound_[1] = std::max(overlap_bound_[1], Engine::kOverlapLoadMargin * wall);
      }
      if (plane_) {
        const double plane = hertz_peak_overlap(m, r, pair_plane_.E_star, v) / r;
        overlap_bound_[2] = std::max(overlap_bound_[2], Engine::kOverlapLoadMargin * plane);
      }
    }
  }

  void kick(double dt) {
    for (std::size_t i = 0; i < g_.size(); ++i) {
      const double a = 0.5 * dt / g_.m[i], b = 0.5 * dt / g_.inertia[i];
      g_.vx[i] += a * g_.fx[i] + 0.5 * dt * gravity_[0]; g_.vy[i] += a * g_.fy[i]; g_.vz[i] += a * g_.fz[i] + 0.5 * dt * gravity_[2];
      g_.wx[i] += b * g_.tx[i]; g_.wy[i] += b * g_.ty[i]; g_.wz[i] += b * g_.tz[i];
    }
    // the lid, pulled by mu P A and held back by the grains, once the grains are packed
    if (lid_free_) U_ += 0.5 * dt * (spec_.friction_ratio * spec_.pressure * area() + lid_force_[0]) / lid_mass_;
  }

  void drift(double dt) {
    // The affine field k z (k = U/Z) takes the grains from the bottom's speed to the lid's; the
    // displacements beyond it bound how far a pair or a grain and a wall have closed in.
    const double k = U_ / Z_;
    for (std::size_t i = 0; i < g_.size(); ++i) {
      g_.px[i] += (g_.vx[i] - k * g_.z[i]) * dt;
      g_.py[i] += g_.vy[i] * dt;
      g_.pz[i] += g_.vz[i] * dt;
      g_.x[i] += g_.vx[i] * dt;
      g_.y[i] += g_.vy[i] * dt;
      g_.z[i] += g_.vz[i] * dt;
      g_.x[i] -= L_ * std::floor(g_.x[i] / L_);
      g_.y[i] -= W_ * std::floor(g_.y[i] / W_);
    }
    affine_closing_ += std::abs(k) * (2.0 * r_max_ + skin_) * dt;
    // the servo: the lid moves at servo_speed per P A of imbalance between the grains' push and P A
    const double PA = spec_.pressure * area();
    Zdot_ = spec_.servo_speed * (lid_force_[2] - PA) / PA;
    X_ = std::fmod(X_ + U_ * dt, L_);
    Z_ += Zdot_ * dt;
  }

  // A pair (or grain and wall sphere) unlisted at the rebuild had a gap above the skin. Its gap
  // closes at most by the two displacements beyond the affine field, the affine field's own
  // difference across the pair's height difference (< 2 r_max + skin while the gap is below the
  // skin; at a wall the field differs from the wall's speed by less over its reach) and, at the
  // lid, the lid's own normal motion.
  bool needs_rebuild() const {
    double d2 = 0;
    for (std::size_t i = 0; i < g_.size(); ++i) d2 = std::max(d2, g_.px[i] * g_.px[i] + g_.py[i] * g_.py[i] + g_.pz[i] * g_.pz[i]);
    return 2.0 * std::sqrt(d2) + affine_closing_ + std::abs(Z_ - Z_at_rebuild_) > skin_;
  }

  void rebuild() {
    rebuild_grain_pairs();
    rebuild_wall_pairs(false, bottom_pairs_);
    rebuild_wall_pairs(true, lid_pairs_);
    rebuild_plane_pairs(false, bottom_plane_);
    rebuild_plane_pairs(true, lid_plane_);
    std::fill(g_.px.begin(), g_.px.end(), 0.0);
    std::fill(g_.py.begin(), g_.py.end(), 0.0);
    std::fill(g_.pz.begin(), g_.pz.end(), 0.0);
    affine_closing_ = 0;
    Z_at_rebuild_ = Z_;
    ++rebuilds_;
  }

  // Cells of side >= 2 r_max + skin, periodic in x and y, from below the bottom's surface to
  // above the lid's in z.
  void rebuild_grain_pairs() {
    const double reach = 2.0 * r_max_ + skin_;
    const int nx = std::max(3, static_cast<int>(std::floor(L_ / reach))), ny = std::max(3, static_cast<int>(std::floor(W_ / reach)));
    const double hx = L_ / nx, hy = W_ / ny, z_lo = -2.0 * Rb_;
    const int nz = std::max(1, static_cast<int>(std::ceil((Z_ + 2.0 * Rb_ - z_lo) / reach)));
    const std::size_t N = g_.size(), ncell = static_cast<std::size_t>(nx) * ny * nz;
    auto clamp = [](int c, int n) { return std::min(n - 1, std::max(0, c)); };
    std::vector<std::uint32_t> start(ncell + 1, 0), items(N), cell(N);
    for (std::size_t i = 0; i < N; ++i) {
      const int cx = clamp(static_cast<int>(g_.x[i] / hx), nx), cy = clamp(static_cast<int>(g_.y[i] / hy), ny);
      const int cz = clamp(static_cast<int>(std::floor((g_.z[i] - z_lo) / reach)), nz);
      cell[i] = static_cast<std::uint32_t>((cz * ny + cy) * nx + cx);
      ++start[cell[i] + 1];
    }
    for (std::size_t c = 0; c < ncell; ++c) start[c + 1] += start[c];
    {
      std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
      for (std::size_t i = 0; i < N; ++i) items[fill[cell[i]]++] = static_cast<std::uint32_t>(i);
    }
    GrainPairs fresh;
    std::vector<std::uint32_t> near;
    for (std::uint32_t i = 0; i < N; ++i) {
      near.clear();
      const int cx = static_cast<int>(cell[i] % nx), cy = static_cast<int>(cell[i] / nx) % ny,
                cz = static_cast<int>(cell[i] / (static_cast<std::uint32_t>(nx) * ny));
      for (int dz = -1; dz <= 1; ++dz) {
        if (cz + dz < 0 || cz + dz >= nz) continue;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const std::size_t q = static_cast<std::size_t>(((cz + dz) * ny + (cy + dy + ny) % ny) * nx + (cx + dx + nx) % nx);
            for (std::uint32_t k = start[q]; k < start[q + 1]; ++k)
              if (items[k] > i) near.push_back(items[k]);
          }
      }
      // the candidates within reach, then in increasing j (the order carry_histories merges in)
      std::size_t kept = 0;
      for (const std::uint32_t j : near) {
        const double sx = nearest_image(g_.x[i] - g_.x[j], L_), sy = nearest_image(g_.y[i] - g_.y[j], W_), sz = g_.z[i] - g_.z[j];
        const double rc = g_.r[i] + g_.r[j] + skin_;
        if (sx * sx + sy * sy + sz * sz < rc * rc) near[kept++] = j;
      }
      std::sort(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(kept));
      for (std::size_t q = 0; q < kept; ++q) {
        fresh.i.push_back(i);
        fresh.j.push_back(near[q]);
      }
    }
    carry_histories(fresh, grain_pairs_, grain_pairs_.j, fresh.j);
    grain_pairs_ = std::move(fresh);
  }

  // The wall sphere k's centre as seen from grain i (its nearest image).
  void wall_separation(bool lid, std::uint32_t i, std::uint32_t k, double sep[3]) const {
    sep[0] = nearest_image(g_.x[i] - wall_.x[k] - (lid ? X_ : 0.0), L_);
    sep[1] = nearest_image(g_.y[i] - wall_.y[k], W_);
    sep[2] = g_.z[i] - (lid ? Z_ + Rb_ : -Rb_);
  }

  void rebuild_wall_pairs(bool lid, WallPairs& list) {
    WallPairs fresh;
    for (std::uint32_t i = 0; i < g_.size(); ++i) {
      const bool close = lid ? g_.z[i] > Z_ - r_max_ - skin_ : g_.z[i] < r_max_ + skin_;
      if (!close) continue;
      for (std::uint32_t k = 0; k < wall_.size(); ++k) {
        double sep[3];
        wall_separation(lid, i, k, sep);
        const double rc = g_.r[i] + Rb_ + skin_;
        if (sep[0] * sep[0] + sep[1] * sep[1] + sep[2] * sep[2] < rc * rc) {
          fresh.i.push_back(i);
          fresh.k.push_back(k);
        }
      }
    }
    carry_histories(fresh, list, list.k, fresh.k);
    list = std::move(fresh);
  }

  // The height of grain i's centre above the bottom's plane, or below the lid's.
  double plane_height(bool lid, std::uint32_t i) const { return lid ? Z_ - plane_z_ - g_.z[i] : g_.z[i] - plane_z_; }

  void rebuild_plane_pairs(bool lid, PlanePairs& list) {
    PlanePairs fresh;
    if (plane_)
      for (std::uint32_t i = 0; i < g_.size(); ++i)
        if (plane_height(lid, i) < g_.r[i] + skin_) fresh.i.push_back(i);
    carry_histories(fresh, list, list.i, fresh.i);  // one contact per grain: the grain is the key
    list = std::move(fresh);
  }

  void add(std::uint32_t i, WallShearPartner partner, const sphere_contact::Forces& c, bool plane = false) {
    g_.fx[i] += c.F[0]; g_.fy[i] += c.F[1]; g_.fz[i] += c.F[2];
    g_.tx[i] += c.torque_i[0]; g_.ty[i] += c.torque_i[1]; g_.tz[i] += c.torque_i[2];
    if (c.overlap > overlap_bound_[partner == WallShearPartner::grain ? 0 : plane ? 2 : 1]) {
      static const char* const kinds[] = {"two grains", "a grain and the bottom", "a grain and the lid"};
      throw std::runtime_error("wall shear: an overlap of " + std::string(kinds[static_cast<int>(partner)]) + " reached " +
                               std::to_string(c.overlap) + " of a radius at t = " + std::to_string(t_) +
                               " s, above the bound of an impact at max_impact_speed = " +
                               std::to_string(spec_.max_impact_speed) + " m/s; lower the time step or the pressure, or "
                               "declare a larger max_impact_speed");
    }
    max_overlap_ = std::max(max_overlap_, c.overlap);
  }

  void record(bool keep, std::uint32_t i, WallShearPartner partner, const sphere_contact::Forces& c, const double sep[3]) {
    if (!keep) return;
    WallShearContact w;
    w.i = i;
    w.partner = partner;
    for (int a = 0; a < 3; ++a) {
      w.force[a] = c.F[a];
      w.branch[a] = sep[a];
    }
    contacts_.push_back(w);
  }

  void forces(bool keep) {
    for (auto* v : {&g_.fx, &g_.fy, &g_.fz, &g_.tx, &g_.ty, &g_.tz}) std::fill(v->begin(), v->end(), 0.0);
    for (int a = 0; a < 3; ++a) lid_force_[a] = bottom_force_[a] = 0.0;
    max_overlap_ = 0;
    contacts_.clear();
    const double dt = spec_.dt;
    for (std::size_t n = 0; n < grain_pairs_.i.size(); ++n) {
      const std::uint32_t i = grain_pairs_.i[n], j = grain_pairs_.j[n];
      const double sep[3] = {nearest_image(g_.x[i] - g_.x[j], L_), nearest_image(g_.y[i] - g_.y[j], W_), g_.z[i] - g_.z[j]};
      // most listed pairs are apart: sphere_contact::evaluate's own test first, before the pair's
      // velocities and reduced mass are gathered
      const double rs = g_.r[i] + g_.r[j];
      if (sep[0] * sep[0] + sep[1] * sep[1] + sep[2] * sep[2] >= rs * rs) {
        grain_pairs_.hist[n] = TangentialHistory{};
        continue;
      }
      const sphere_contact::Pair b{g_.r[i], g_.r[j], {g_.vx[i] - g_.vx[j], g_.vy[i] - g_.vy[j], g_.vz[i] - g_.vz[j]},
                                   {g_.wx[i], g_.wy[i], g_.wz[i]}, {g_.wx[j], g_.wy[j], g_.wz[j]}};
      sphere_contact::Forces c;
      if (!sphere_contact::evaluate(pair_grain_, sep, b, g_.m[i] * g_.m[j] / (g_.m[i] + g_.m[j]), dt, grain_pairs_.hist[n], c))
        continue;
      add(i, WallShearPartner::grain, c);
      g_.fx[j] -= c.F[0]; g_.fy[j] -= c.F[1]; g_.fz[j] -= c.F[2];
      g_.tx[j] += c.torque_j[0]; g_.ty[j] += c.torque_j[1]; g_.tz[j] += c.torque_j[2];
      record(keep, i, WallShearPartner::grain, c, sep);
    }
    wall_forces(false, bottom_pairs_, bottom_force_, keep);
    wall_forces(true, lid_pairs_, lid_force_, keep);
    plane_forces(false, bottom_plane_, bottom_force_, keep);
    plane_forces(true, lid_plane_, lid_force_, keep);
    packed_ = packed_ || lid_force_[2] >= spec_.pressure * area();
  }

  // The grains against one wall's spheres (infinite mass: m* = m_i; the lid translates at (U, 0, dZ/dt)).
  void wall_forces(bool lid, WallPairs& list, double on_wall[3], bool keep) {
    const double wall_v[3] = {lid ? U_ : 0.0, 0.0, lid ? Zdot_ : 0.0};
    for (std::size_t n = 0; n < list.i.size(); ++n) {
      const std::uint32_t i = list.i[n];
      double sep[3];
      wall_separation(lid, i, list.k[n], sep);
      const sphere_contact::Pair b{g_.r[i], Rb_, {g_.vx[i] - wall_v[0], g_.vy[i] - wall_v[1], g_.vz[i] - wall_v[2]},
                                   {g_.wx[i], g_.wy[i], g_.wz[i]}, {0.0, 0.0, 0.0}};
      sphere_contact::Forces c;
      if (!sphere_contact::evaluate(pair_wall_, sep, b, g_.m[i], spec_.dt, list.hist[n], c)) continue;
      add(i, lid ? WallShearPartner::lid : WallShearPartner::bottom, c);
      for (int a = 0; a < 3; ++a) on_wall[a] -= c.F[a];
      record(keep, i, lid ? WallShearPartner::lid : WallShearPartner::bottom, c, sep);
    }
  }

  // The grains against one wall's plane (infinite mass; the contact point at the plane, so the
  // branch is the centre's height along the normal, as the chute records its flat wall's).
  void plane_forces(bool lid, PlanePairs& list, double on_wall[3], bool keep) {
    const double wall_v[3] = {lid ? U_ : 0.0, 0.0, lid ? Zdot_ : 0.0};
    for (std::size_t n = 0; n < list.i.size(); ++n) {
      const std::uint32_t i = list.i[n];
      const double height = plane_height(lid, i);
      const sphere_contact::Pair b{g_.r[i], 0.0, {g_.vx[i] - wall_v[0], g_.vy[i] - wall_v[1], g_.vz[i] - wall_v[2]},
                                   {g_.wx[i], g_.wy[i], g_.wz[i]}, {0.0, 0.0, 0.0}};
      sphere_contact::Forces c;
      if (!sphere_contact::evaluate_plane(pair_plane_, height, !lid, b, g_.m[i], spec_.dt, list.hist[n], c)) continue;
      const WallShearPartner partner = lid ? WallShearPartner::lid : WallShearPartner::bottom;
      add(i, partner, c, true);
      for (int a = 0; a < 3; ++a) on_wall[a] -= c.F[a];
      const double branch[3] = {0.0, 0.0, lid ? -height : height};
      record(keep, i, partner, c, branch);
    }
  }

  WallShearRow measure(double t) const {
    WallShearRow row;
    row.t = t;
    row.lid_speed = U_;
    row.lid_z = Z_;
    row.released = lid_free_;
    for (int a = 0; a < 3; ++a) {
      row.bottom_force[a] = bottom_force_[a];
      row.lid_force[a] = lid_force_[a];
    }
    double ke = 0;
    for (std::size_t i = 0; i < g_.size(); ++i) {
      ke += g_.m[i] * (g_.vx[i] * g_.vx[i] + g_.vy[i] * g_.vy[i] + g_.vz[i] * g_.vz[i]);
      row.momentum[0] += g_.m[i] * g_.vx[i];
      row.momentum[1] += g_.m[i] * g_.vy[i];
      row.momentum[2] += g_.m[i] * g_.vz[i];
    }
    row.kinetic_energy = 0.5 * ke;
    row.max_overlap = max_overlap_;
    return row;
  }

  WallShearFrame frame(double t) const {
    WallShearFrame f;
    f.t = t;
    f.L = L_;
    f.W = W_;
    f.lid_z = Z_;
    f.lid_speed = U_;
    f.lid_z_speed = Zdot_;
    f.x = g_.x; f.y = g_.y; f.z = g_.z;
    f.vx = g_.vx; f.vy = g_.vy; f.vz = g_.vz;
    f.radius = g_.r;
    f.mass = g_.m;
    f.contacts = contacts_;
    return f;
  }
};

}  // namespace

WallShearResult run_wall_shear(const Material& material, const BaseSpec& base, const WallShearSpec& spec,
                               const std::function<void(const WallShearFrame&)>& sample,
                               const std::function<void(double)>& progress, const WallShearCheckpoints& checkpoints) {
  WallCell cell(material, base, spec);
  return cell.run(sample, progress, checkpoints);
}

}  // namespace basalt::dem
