// apps/cli.h: what every meshsal executable shares: common flags, the stages' option flags (their
// defaults come from the library's options structs), and the mapping of errors to exit codes.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>

namespace meshsal::cli {

/// Exit codes (sysexits.h values), documented in docs/cli.md.
enum Exit : int {
  kOk = 0,
  kUsage = 64,     ///< bad command line
  kBadInput = 65,  ///< the input's content is unusable (InputError, MissingPropertyError)
  kInternal = 70,  ///< a numerical or internal failure (SolverError, anything unexpected)
  kIO = 74,        ///< a file could not be opened, read or written (IOError)
};

struct CommonOptions {
  bool quiet = false;
  bool verbose = false;
  int threads = 0;  ///< 0 = every core
};

/// --quiet, --verbose, --threads.
void add_common_options(CLI::App& app, CommonOptions& common);

/// Applies --quiet/--verbose/--threads to the library.
void apply_common_options(const CommonOptions& common);

/// Positional INPUT and OUTPUT ("-" = stdin/stdout).
void add_input_output(CLI::App& app, std::string& input, std::string& output,
                      const std::string& output_help);

/// Parses, runs `body`, prints any error as one line "<program>: error: <message>" on stderr and
/// returns the exit code.
int run(CLI::App& app, int argc, char** argv, const std::function<void()>& body);

/// Validators for numeric options whose refusal reads as a sentence. Each returns "must be ..."
/// and `run` prints it after the option's name, as one line:
///   meshsal-segment: usage error: --segments must be at least 1
/// The `int` overloads are for integer options (counts, sizes) and also refuse "2.5" ("must be a
/// whole number"); the others accept any finite number (strtod syntax) and refuse nan and inf.
CLI::Validator number();                       ///< any finite number: "must be a number"
CLI::Validator positive();                     ///< > 0: "must be a positive number"
CLI::Validator non_negative();                 ///< >= 0: "must not be negative"
CLI::Validator at_least(int lo);               ///< integer >= lo: "must be at least 1"
CLI::Validator at_least(double lo);            ///< number >= lo
CLI::Validator between(int lo, int hi);        ///< integer in [lo, hi]: "must be between 2 and 256"
CLI::Validator between(double lo, double hi);  ///< number in [lo, hi]

/// `x` as "%g" prints it (what the validators' messages show).
std::string number_text(double x);

/// The one line `run` prints for a command-line error (CLI11's message, its "NAME: must ..."
/// joined as "NAME must ...", newlines folded into spaces).
std::string usage_message(const CLI::ParseError& e);

/// Refuses to write binary `.om` to a terminal.
void check_output_target(const std::string& output);

}  // namespace meshsal::cli
