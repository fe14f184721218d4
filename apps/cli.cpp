#include "cli.h"

#include <meshsal/error.h>
#include <meshsal/log.h>
#include <meshsal/version.h>

#include <unistd.h>

#include <iostream>
#include <new>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace meshsal::cli {

void add_common_options(CLI::App& app, CommonOptions& c) {
  app.add_flag("-q,--quiet", c.quiet, "Print nothing but errors");
  app.add_flag("-v,--verbose", c.verbose, "Print what each step does and how long it takes");
  app.add_option("-j,--threads", c.threads, "Worker threads (0 = every core); results do not depend on it")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.set_version_flag("--version", std::string(version()));
}

void apply_common_options(const CommonOptions& c) {
  set_log_level(c.quiet ? LogLevel::Quiet : (c.verbose ? LogLevel::Info : LogLevel::Warning));
#ifdef _OPENMP
  if (c.threads > 0) omp_set_num_threads(c.threads);
#endif
}

void add_input_output(CLI::App& app, std::string& input, std::string& output,
                      const std::string& output_help) {
  app.add_option("INPUT", input, "Input mesh (.obj .off .ply .stl .om), - for .om on stdin")->required();
  app.add_option("OUTPUT", output, output_help)->required();
}

void check_output_target(const std::string& output) {
  if (output == "-" && ::isatty(STDOUT_FILENO))
    throw IOError("refusing to write binary .om to a terminal (redirect stdout or name a file)");
}

int run(CLI::App& app, int argc, char** argv, const std::function<void()>& body) {
  const std::string name = app.get_name();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << name << ": usage error: " << e.what() << " (see --help)\n";
    return kUsage;
  }
  try {
    body();
    return kOk;
  } catch (const OptionError& e) {
    std::cerr << name << ": usage error: " << e.what() << "\n";
    return kUsage;
  } catch (const InputError& e) {
    std::cerr << name << ": error: " << e.what() << "\n";
    return kBadInput;
  } catch (const IOError& e) {
    std::cerr << name << ": error: " << e.what() << "\n";
    return kIO;
  } catch (const SolverError& e) {
    std::cerr << name << ": error: " << e.what() << "\n";
    return kInternal;
  } catch (const std::bad_alloc&) {
    std::cerr << name << ": error: out of memory\n";
    return kInternal;
  } catch (const std::exception& e) {
    std::cerr << name << ": internal error: " << e.what() << "\n";
    return kInternal;
  }
}

}  // namespace meshsal::cli
