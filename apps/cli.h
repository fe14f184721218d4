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

/// Refuses to write binary `.om` to a terminal.
void check_output_target(const std::string& output);

}  // namespace meshsal::cli
