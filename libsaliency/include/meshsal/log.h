// meshsal/log.h: where the library's messages and progress go.
//
// Everything goes to stderr (never stdout, which may carry mesh bytes). The default level is
// Warning, so that a program linking the library sees warnings and nothing else; the apps set the
// level from --quiet / --verbose.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <string>

namespace meshsal {

enum class LogLevel { Quiet = 0, Warning = 1, Info = 2, Debug = 3 };

void set_log_level(LogLevel level);
LogLevel log_level();

void log_warning(const std::string& message);  ///< "meshsal: warning: <message>"
void log_info(const std::string& message);     ///< "meshsal: <message>"
void log_debug(const std::string& message);    ///< "meshsal: <message>" at Debug level

/// Progress of one long loop, printed to stderr at Info level as "<label>: 10% 20% ... done".
/// Nothing is printed for work that finishes within half a second. Thread-safe `advance`.
class Progress {
public:
  Progress(std::string label, std::size_t total);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  void advance(std::size_t n = 1);

private:
  std::string label_;
  std::size_t total_;
  std::atomic<std::size_t> done_{0};
  std::atomic<int> printed_decile_{0};
  std::chrono::steady_clock::time_point start_;
};

/// Wall-clock seconds since construction; `log_info(label + " took Xs")` on `report()`.
class Timer {
public:
  Timer() : start_(std::chrono::steady_clock::now()) {}
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace meshsal
