#include "cli.h"
#include "hugepages.h"

#include <meshsal/error.h>
#include <meshsal/log.h>
#include <meshsal/version.h>

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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
      ->check(at_least(0));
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

std::string number_text(double x) {
  char s[32];
  std::snprintf(s, sizeof s, "%g", x);
  return s;
}

namespace {

/// Parses the whole of `s` as a finite number (the syntax CLI11 converts floats with).
bool parse_number(const std::string& s, double& x) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  x = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && errno != ERANGE && std::isfinite(x);
}

/// Parses the whole of `s` as an integer (base 0, as CLI11 converts integers).
bool parse_integer(const std::string& s, long long& x) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  x = std::strtoll(s.c_str(), &end, 0);
  return end == s.c_str() + s.size() && errno != ERANGE;
}

}  // namespace

CLI::Validator number() {
  return CLI::Validator(
      [](std::string& s) {
        double x = 0;
        return parse_number(s, x) ? std::string() : std::string("must be a number");
      },
      "");
}

CLI::Validator positive() {
  return CLI::Validator(
      [](std::string& s) {
        double x = 0;
        return parse_number(s, x) && x > 0 ? std::string() : std::string("must be a positive number");
      },
      "POSITIVE");
}

CLI::Validator non_negative() {
  return CLI::Validator(
      [](std::string& s) {
        double x = 0;
        if (!parse_number(s, x)) return std::string("must be a number, 0 or more");
        return x >= 0 ? std::string() : std::string("must not be negative");
      },
      "NONNEGATIVE");
}

CLI::Validator at_least(int lo) {
  const std::string bound = std::to_string(lo);
  return CLI::Validator(
      [lo, bound](std::string& s) {
        long long x = 0;
        if (!parse_integer(s, x)) return "must be a whole number, at least " + bound;
        return x >= lo ? std::string() : "must be at least " + bound;
      },
      "at least " + bound);
}

CLI::Validator at_least(double lo) {
  const std::string bound = number_text(lo);
  return CLI::Validator(
      [lo, bound](std::string& s) {
        double x = 0;
        if (!parse_number(s, x)) return "must be a number, at least " + bound;
        return x >= lo ? std::string() : "must be at least " + bound;
      },
      "at least " + bound);
}

CLI::Validator between(int lo, int hi) {
  const std::string range = std::to_string(lo) + " and " + std::to_string(hi);
  return CLI::Validator(
      [lo, hi, range](std::string& s) {
        long long x = 0;
        if (!parse_integer(s, x)) return "must be a whole number between " + range;
        return x >= lo && x <= hi ? std::string() : "must be between " + range;
      },
      "in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

CLI::Validator between(double lo, double hi) {
  const std::string range = number_text(lo) + " and " + number_text(hi);
  return CLI::Validator(
      [lo, hi, range](std::string& s) {
        double x = 0;
        if (!parse_number(s, x)) return "must be a number between " + range;
        return x >= lo && x <= hi ? std::string() : "must be between " + range;
      },
      "in [" + number_text(lo) + ", " + number_text(hi) + "]");
}

std::string usage_message(const CLI::ParseError& e) {
  std::string m = e.what();
  for (char& c : m)
    if (c == '\n' || c == '\r') c = ' ';
  while (!m.empty() && m.back() == ' ') m.pop_back();
  // CLI::ValidationError is "NAME: <the validator's text>"; ours say "must ...".
  const std::size_t at = m.find(": must ");
  if (dynamic_cast<const CLI::ValidationError*>(&e) && at != std::string::npos &&
      m.find(' ') > at)
    return m.erase(at, 1);
  // CLI::ConversionError for a number option given a word: "Could not convert: NAME = VALUE".
  const std::string prefix = "Could not convert: ";
  const std::size_t eq = m.find(" = ");
  if (dynamic_cast<const CLI::ConversionError*>(&e) && m.rfind(prefix, 0) == 0 &&
      eq != std::string::npos)
    return m.substr(prefix.size(), eq - prefix.size()) + " must be a number, not '" +
           m.substr(eq + 3) + "'";
  return m + " (see --help)";
}

void check_output_target(const std::string& output) {
  if (output == "-" && ::isatty(STDOUT_FILENO))
    throw IOError("refusing to write binary .om to a terminal (redirect stdout or name a file)");
}

int run(CLI::App& app, int argc, char** argv, const std::function<void()>& body) {
  const std::string name = app.get_name();
  try {
    app.parse(argc, argv);
    reexec_with_huge_pages(argv);  // after the parse, so that --help and usage errors do not pay for it
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << name << ": usage error: " << usage_message(e) << "\n";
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
