// Output files of every command (docs/user-guide.md, "Outputs"): profile.csv, summary.json, the plot.
// Every file is written atomically (temporary file, fsync, rename), so a crash never leaves a
// half-written result behind.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "basalt/continuum/profile.hpp"
#include "basalt/coupling/block_average.hpp"

namespace basalt::coupling {

// Exclusive use of an output directory by one process (an advisory lock on DIR/.basalt.lock,
// which the system releases when the process ends, however it ends). A second run into the
// same directory throws std::runtime_error naming the holder's pid. Once held, the temporaries
// that processes killed while writing left in the directory and its snapshots/ are removed.
class OutputDirLock {
 public:
  explicit OutputDirLock(const std::filesystem::path& dir);
  ~OutputDirLock();
  OutputDirLock(const OutputDirLock&) = delete;
  OutputDirLock& operator=(const OutputDirLock&) = delete;

 private:
  int fd_ = -1;
};

std::string code_version();

// Write `text` to `path` atomically; throws std::runtime_error naming the path on failure.
void write_file_atomically(const std::filesystem::path& path, const std::string& text);

// A list of numbers as a TOML array, each to 6 significant digits: "[0, 0.15, 0.25]" (the form
// the parameter files under cases/calibration/ and `basalt check` both print).
std::string toml_number_array(const std::vector<double>& v);

// Header lines that every output file carries.
struct OutputHeader {
  std::string case_name, model, source;  // source: the case file or the imported dump
};

std::string profile_csv(const OutputHeader& h, const continuum::Profile& p,
                        const ProfileErrors* errors = nullptr);

// A flat JSON object of numbers, strings and booleans (NaN and inf are written as null).
class JsonObject {
 public:
  using Value = std::variant<double, std::string, bool, long long>;
  JsonObject& set(const std::string& key, Value v);
  std::string str() const;

 private:
  std::vector<std::pair<std::string, Value>> entries_;
};

// summary.json of a continuum result, with the schema's required keys first.
JsonObject summary_json(const OutputHeader& h, const continuum::ModelResult& r, double theta_deg,
                        double R_a, double H_over_d, double wall_time_s);

// The file coupling/scripts/<script_name> as this binary finds it: in BASALT_SCRIPT_DIR, else
// scripts/ beside the executable (or the Python module), else the installed share/basalt/scripts.
// Empty when it is in none of them; `looked` (if given) then lists the places tried.
std::filesystem::path find_script(const std::string& script_name, std::string* looked = nullptr);

// Runs coupling/scripts/<script_name> with the Python found at configure time (CMake's
// BASALT_PLOT_PYTHON: Python_EXECUTABLE, else /usr/bin/python3, else python3 on PATH; BASALT_PYTHON
// and BASALT_SCRIPT_DIR override interpreter and script at run time). Returns false, with the reason, when Python, matplotlib or
// the script is missing or the script fails.
bool run_plot_script(const std::string& script_name, const std::vector<std::string>& args,
                     std::string* why_not = nullptr);

// Runs the plotting script on the given profile.csv files (several models overlaid) and writes
// `png`. Returns false (and the reason) when Python with matplotlib is not available.
bool plot_profiles(const std::vector<std::filesystem::path>& csv_files,
                   const std::filesystem::path& png, const std::string& title,
                   std::string* why_not = nullptr);

}  // namespace basalt::coupling
