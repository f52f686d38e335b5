// The compiled half of the Python module `basalt` (python/basalt/__init__.py is the other):
// thin bindings of the library calls the CLI makes, so that a result from Python is the CLI's
// result. Long calls (solves, sweeps, DEM runs) release the GIL.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <filesystem>
#include <memory>
#include <optional>
#include <map>
#include <string>
#include <vector>

#include "basalt/continuum/closures.hpp"
#include "basalt/coupling/case.hpp"
#include "basalt/coupling/import_fit_commands.hpp"
#include "basalt/coupling/output.hpp"
#include "basalt/coupling/profile_reader.hpp"
#include "basalt/coupling/run_command.hpp"
#include "basalt/coupling/scene_mapping.hpp"
#include "basalt/coupling/shear_command.hpp"
#include "basalt/coupling/wall_shear_command.hpp"
#include "basalt/coupling/solve_command.hpp"
#include "basalt/coupling/sweep_command.hpp"
#include "basalt/dem/engine.hpp"

namespace py = pybind11;
using namespace basalt;

namespace {

// A solved model together with the case it was solved for (its files need both).
struct Solution {
  coupling::Case c;
  coupling::SolvedModel m;
};

py::array_t<double> array_of(const std::vector<double>& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

// The columns a profile and its standard errors share (profile.csv's names; errors get _err).
template <class Columns>
void put_columns(py::dict& d, const Columns& c, const std::string& suffix) {
  using V = std::vector<double> Columns::*;
  const std::pair<const char*, V> cols[] = {{"phi", &Columns::phi}, {"u", &Columns::u},
                                            {"gammadot", &Columns::gammadot}, {"T", &Columns::T},
                                            {"P", &Columns::P}, {"tau", &Columns::tau},
                                            {"mu", &Columns::mu}, {"I", &Columns::I}};
  for (const auto& [name, member] : cols) d[(name + suffix).c_str()] = array_of(c.*member);
}

py::dict profile_dict(const continuum::Profile& p) {
  py::dict d;
  d["z_over_d"] = array_of(p.z);
  put_columns(d, p, "");
  return d;
}

std::string summary_text(const Solution& s) {
  const coupling::OutputHeader header{s.c.name, s.m.result.model, s.c.source};
  return coupling::summary_json(header, s.m.result, s.c.flow.theta_deg,
                                coupling::continuum_scene(s.c).R_a, s.c.flow.H_over_d,
                                s.m.wall_time_s)
      .str();
}

py::handle g_case_error, g_no_steady_flow;

// A DEM command run without the GIL, which SIGINT/SIGTERM (or dem::request_stop) end with a
// checkpoint and an exception: that exception becomes `stopped` and its message, any other
// failure propagates as it is. The stop flag is cleared before and after.
struct StoppableRun {
  int rc = 0;
  bool stopped = false;
  std::string message;
};
template <class Run>
StoppableRun run_stoppable(Run&& run) {
  StoppableRun r;
  dem::clear_stop_request();
  {
    py::gil_scoped_release release;
    try {
      r.rc = run();
    } catch (const std::exception& e) {
      if (!dem::stop_requested()) throw;
      r.message = e.what();
    }
  }
  r.stopped = dem::stop_requested();
  dem::clear_stop_request();
  return r;
}

}  // namespace

PYBIND11_MODULE(_basalt, m) {
  m.doc() = "basalt's compiled core; use the package `basalt`, not this module.";

  // CaseError keeps file, line, key, value and problem as attributes (set by the translator).
  g_case_error = PyErr_NewException("basalt._basalt.CaseError", PyExc_ValueError, nullptr);
  m.attr("CaseError") = py::handle(g_case_error);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const coupling::CaseError& e) {
      py::object exc = py::reinterpret_borrow<py::object>(g_case_error)(e.what());
      exc.attr("file") = e.file();
      exc.attr("line") = e.line();
      exc.attr("key") = e.key();
      exc.attr("value") = e.value();
      exc.attr("problem") = e.problem();
      PyErr_SetObject(g_case_error.ptr(), exc.ptr());
    } catch (const continuum::NoSteadyFlow& e) {
      PyErr_SetString(g_no_steady_flow.ptr(), e.what());
    }
  });
  // The scene has no steady flow in the model (below onset, levitation, ...): not a failure.
  g_no_steady_flow = PyErr_NewException("basalt._basalt.NoSteadyFlow", PyExc_ArithmeticError, nullptr);
  m.attr("NoSteadyFlow") = py::handle(g_no_steady_flow);

  m.def("version", &coupling::code_version, "basalt's code version (git describe)");

  py::class_<coupling::Case>(m, "Case")
      .def_property_readonly("name", [](const coupling::Case& c) { return c.name; })
      .def_property_readonly("source", [](const coupling::Case& c) { return c.source; })
      .def("describe", &coupling::describe_case, "the resolved scene, as `basalt check` prints it")
      .def("scene",
           [](const coupling::Case& c) {
             const continuum::ContinuumScene s = coupling::continuum_scene(c);
             py::dict d;
             d["theta_deg"] = s.theta_deg;
             d["hold_up_over_d"] = s.hold_up;
             d["R_a"] = s.R_a;
             d["mu_pw"] = s.mu_pw;
             d["e_n"] = s.kinetic.e_n;
             d["mu_p"] = s.kinetic.mu_p;
             d["e_n_base"] = s.e_n_base;
             return d;
           },
           "the continuum scene of the case (dimensionless)")
      .def_property_readonly("models", [](const coupling::Case& c) {
        std::vector<std::string> names;
        for (auto model : c.continuum.models) names.emplace_back(coupling::to_string(model));
        return names;
      });

  m.def("load_case",
        [](const std::string& path, const std::vector<std::pair<std::string, std::string>>& ov) {
          std::vector<coupling::CaseOverride> o;
          for (const auto& [k, v] : ov) o.push_back({k, v});
          return coupling::load_case(path, o);
        },
        py::arg("path"), py::arg("overrides") = std::vector<std::pair<std::string, std::string>>{});

  py::class_<Solution>(m, "Solution")
      .def_property_readonly("model", [](const Solution& s) { return s.m.result.model; })
      .def_property_readonly("profile", [](const Solution& s) { return profile_dict(s.m.result.profile); })
      .def_property_readonly("summary_json", &summary_text)
      .def_property_readonly("extras", [](const Solution& s) { return s.m.result.extras; })
      .def_property_readonly("wall_time_s", [](const Solution& s) { return s.m.wall_time_s; })
      .def("write",
           [](Solution& s, const std::string& dir, bool plot) {
             std::filesystem::create_directories(dir);
             coupling::write_model_outputs(s.c, s.m, dir, plot);
           },
           py::arg("dir"), py::arg("plot") = false);

  m.def("solve",
        [](const coupling::Case& c, const std::string& model) {
          Solution s{c, {}};
          {
            py::gil_scoped_release release;
            s.m = coupling::solve_model(c, model);
          }
          return s;
        },
        py::arg("case"), py::arg("model"));

  m.def("sweep_table",
        [](const coupling::Case& c, const std::vector<std::pair<std::string, std::vector<double>>>& axes,
           const std::vector<std::string>& models, unsigned threads) {
          coupling::SweepSpec spec;
          spec.source = c.source + " (python)";
          spec.base = c;
          spec.models = models;
          spec.threads = threads;
          static const std::map<std::string, coupling::SweepAxisParameter> names{
              {"R_a", coupling::SweepAxisParameter::R_a},
              {"theta_deg", coupling::SweepAxisParameter::theta_deg},
              {"hold_up_over_d", coupling::SweepAxisParameter::hold_up_over_d},
              {"H_over_d", coupling::SweepAxisParameter::H_over_d},
              {"e_n", coupling::SweepAxisParameter::e_n},
              {"mu_p", coupling::SweepAxisParameter::mu_p},
              {"e_n_base", coupling::SweepAxisParameter::e_n_base}};
          for (const auto& [name, values] : axes) {
            const auto it = names.find(name);
            if (it == names.end())
              throw py::value_error("unknown sweep parameter '" + name +
                                    "' (allowed: R_a, theta_deg, hold_up_over_d, H_over_d, e_n, "
                                    "mu_p, e_n_base)");
            if (values.empty()) throw py::value_error("sweep axis '" + name + "' has no values");
            spec.axes.push_back({it->second, name, values});
          }
          if (spec.axes.empty()) throw py::value_error("a sweep needs at least one axis");
          for (const auto& model : models) {
            const auto& known = coupling::continuum_model_names();
            if (std::find(known.begin(), known.end(), model) == known.end())
              throw py::value_error("unknown model '" + model + "' (allowed: " +
                                    coupling::continuum_model_list() + ")");
          }
          py::gil_scoped_release release;
          return coupling::sweep_table_csv(spec, coupling::run_sweep(spec));
        },
        py::arg("case"), py::arg("axes"), py::arg("models"), py::arg("threads") = 0);

  m.def("kinetic_closures",
        [](py::array_t<double> phi, py::array_t<double> e_n, py::array_t<double> mu_p, double phi_c,
           bool berzi_lambda) {
          auto P = phi.unchecked<1>();
          auto E = e_n.unchecked<1>();
          auto M = mu_p.unchecked<1>();
          const py::ssize_t n = P.shape(0);
          if (E.shape(0) != n || M.shape(0) != n)
            throw py::value_error("phi, e_n and mu_p must have the same length");
          std::map<std::string, std::vector<double>> out;
          for (const char* k : {"g0", "J", "X", "f1", "f2", "f3", "f4", "mu", "I", "T_over_gammadot2"})
            out[k].resize(static_cast<std::size_t>(n));
          for (py::ssize_t i = 0; i < n; ++i) {
            continuum::KineticParameters kp;
            kp.e_n = E(i);
            kp.mu_p = M(i);
            kp.phi_c = phi_c;
            kp.berzi_lambda = berzi_lambda;
            const auto k = continuum::KineticConstants::from(kp);
            const auto t = continuum::transport_coefficients(P(i), k);
            const auto j = static_cast<std::size_t>(i);
            out["g0"][j] = t.g0;
            out["J"][j] = t.J;
            out["X"][j] = t.X;
            out["f1"][j] = t.f1;
            out["f2"][j] = t.f2;
            out["f3"][j] = t.f3;
            out["f4"][j] = t.f4;
            out["mu"][j] = continuum::kt_friction(P(i), k);
            out["I"][j] = continuum::kt_inertial_number(P(i), k);
            out["T_over_gammadot2"][j] = continuum::kt_temperature_ratio(P(i), k);
          }
          py::dict d;
          for (const auto& [k, v] : out) d[k.c_str()] = array_of(v);
          return d;
        },
        py::arg("phi"), py::arg("e_n"), py::arg("mu_p"), py::arg("phi_c"), py::arg("berzi_lambda"));
  m.attr("calibrated_kinetic_phi_c") = continuum::kCalibratedKineticPhiC;

  m.def("read_profile", [](const std::string& path) {
    const coupling::ProfileTable t = coupling::read_profile_csv(path);
    py::dict d = profile_dict(t.profile);
    if (t.has_errors) put_columns(d, t.errors, "_err");
    return py::make_tuple(d, t.header);
  });

  m.def("import_dumps",
        [](const std::vector<std::string>& dumps, const std::string& out,
           const std::vector<std::string>& contacts, const std::string& name,
           const std::vector<int>& flow_types, const std::vector<int>& base_types, double rho_p,
           std::optional<double> z_base, long long first_step, long long last_step,
           std::size_t stride, double bin, std::optional<double> theta_deg,
           std::optional<double> R_a, const std::string& contact_columns, bool force_on_second,
           bool plot) {
          coupling::ImportRequest r;
          for (const auto& d : dumps) r.atom_dumps.emplace_back(d);
          for (const auto& d : contacts) r.contact_dumps.emplace_back(d);
          r.name = name;
          r.settings.flow_types = flow_types;
          r.settings.base_types = base_types;
          r.settings.rho_p = rho_p;
          r.settings.z_base = z_base;
          r.settings.first_timestep = first_step;
          r.settings.last_timestep = last_step;
          r.settings.stride = stride;
          r.settings.coarse_graining.bin_width = bin;
          if (!contact_columns.empty())
            r.settings.contact_columns = coupling::parse_contact_columns(contact_columns);
          r.settings.contact_columns.force_on_first = !force_on_second;
          r.theta_deg = theta_deg;
          r.R_a = R_a;
          r.plot = plot;
          py::gil_scoped_release release;
          return coupling::import_command(r, out);
        });
  m.def("fit_profiles", [](const std::vector<std::string>& profiles, const std::string& out, bool plot) {
    std::vector<std::filesystem::path> files(profiles.begin(), profiles.end());
    py::gil_scoped_release release;
    return coupling::fit_command(files, out, plot);
  });

  m.def("shear_case", [](const std::string& path, const std::string& out, bool progress) {
    auto c = coupling::load_shear_case(path);  // refusals raise CaseError before anything runs
    py::gil_scoped_release release;
    return coupling::shear_command(c, out, !progress);
  });

  m.def("wall_shear_case", [](const std::string& path, const std::string& out, bool progress, bool resume) {
    auto c = coupling::load_wall_shear_case(path);  // refusals raise CaseError before anything runs
    const StoppableRun r = run_stoppable([&] { return coupling::wall_shear_command(c, out, !progress, resume); });
    return py::make_tuple(r.rc, r.stopped, r.message);
  });

  m.def("run_dem",
        [](const coupling::Case& c, const std::string& out, bool resume, bool progress,
           py::object callback, double every_s) {
          coupling::RunOptions o;
          o.resume = resume;
          o.progress = progress || !callback.is_none();
          o.progress_every_s = every_s;
          // The callback runs on the DEM's thread with the GIL taken back; if it raises, the run
          // stops with a checkpoint (as on Ctrl-C) and the exception is raised after it.
          std::shared_ptr<py::error_already_set> raised;
          if (!callback.is_none())
            o.on_progress = [callback, &raised](const dem::Progress& p) {
              py::gil_scoped_acquire gil;
              if (raised) return;
              try {
                py::dict d;
                d["phase"] = p.phase;
                d["t"] = p.t;
                d["t_end"] = p.t_end;
                d["steps_per_s"] = p.steps_per_s;
                d["eta_s"] = p.eta_s;
                d["steady"] = p.steady;
                d["steady_measure"] = p.steady_measure;
                d["steady_expected_t"] = p.steady_expected_t;
                callback(d);
              } catch (py::error_already_set& e) {
                raised = std::make_shared<py::error_already_set>(std::move(e));
                dem::request_stop();
              }
            };
          const StoppableRun r = run_stoppable([&] { return coupling::run_dem_case(c, out, o); });
          if (raised) throw *raised;
          return py::make_tuple(r.rc, r.stopped, r.message);
        },
        py::arg("case"), py::arg("out"), py::arg("resume"), py::arg("progress"),
        py::arg("callback"), py::arg("every_s"));
}
