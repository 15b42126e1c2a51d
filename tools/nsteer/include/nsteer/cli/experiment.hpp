// `nsteer experiment CASE [ARGS]`: each case lives in its own src/experiment_<case>.cpp and
// registers itself here, like the top-level commands:
//
//   static const nsteer::cli::ExperimentRegistrar reg{{"case1", "tracking accuracy (Table I)",
//       "nsteer experiment case1 [--phantom gelatin|liver] [--seed S] [--out DIR]", &case1_main}};
//
// Shared output helpers: a small JSON writer, the run folder and gnuplot plots.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nsteer/cli/command.hpp>
#include <nsteer/insertion_runner/insertion_runner_node.hpp>

namespace nsteer::cli {

void register_experiment(Command experiment);
const std::vector<Command>& experiments();

struct ExperimentRegistrar {
  explicit ExperimentRegistrar(Command c) { register_experiment(std::move(c)); }
};

// A JSON value built in code, written with stable key order (insertion order).
class Json {
 public:
  Json() = default;                 // null
  Json(double v);                   // NaN/Inf are written as null
  Json(int v) : Json(static_cast<double>(v)) {}
  Json(bool v);
  Json(const char* v) : Json(std::string(v)) {}
  Json(std::string v);
  static Json object();
  static Json array();
  Json& set(const std::string& key, Json value);  // object
  Json& push(Json value);                         // array
  std::string dump(int indent = 2) const;

 private:
  enum class Kind { null, number, boolean, string, object, array };
  void write(std::string& out, int indent, int depth) const;
  Kind kind_ = Kind::null;
  double number_ = 0.0;
  bool boolean_ = false;
  std::string string_;
  std::vector<std::pair<std::string, Json>> members_;
  std::vector<Json> items_;
};

// Creates DIR (and parents); throws std::runtime_error naming the path when it cannot.
void make_output_dir(const std::string& dir);
// Default output folder: runs/<case>-<UTC timestamp>.
std::string default_run_dir(const std::string& name);
// Files and gnuplot (insertion_runner's: a single run writes the same folder layout).
// run_gnuplot returns false with *error when gnuplot is missing or fails; callers report it and
// keep the other outputs.
using insertion_runner::run_gnuplot;
using insertion_runner::write_text_file;

}  // namespace nsteer::cli
