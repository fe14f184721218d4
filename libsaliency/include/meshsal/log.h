// meshsal/log.h: where the library's messages and progress go.
//
// Everything goes to stderr (never stdout, which may carry mesh bytes). The default level is
// Warning, so that a program linking the library sees warnings and nothing else; the apps set the
// level from --quiet / --verbose.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace meshsal {

enum class LogLevel { Quiet = 0, Warning = 1, Info = 2, Debug = 3 };

void set_log_level(LogLevel level);
LogLevel log_level();

void log_warning(const std::string& message);  ///< "meshsal: warning: <message>"
void log_info(const std::string& message);     ///< "meshsal: <message>"
void log_debug(const std::string& message);    ///< "meshsal: <message>" at Debug level

/// Holds the lines the calling thread logs while it lives instead of writing them, and those of
/// the Progress loops it starts (from whichever thread reports them; such a Progress must end
/// before the capture does), for work run ahead on a thread of its own whose messages belong
/// later (the job's Ncut runs beside describe: its warnings come after describe's lines, and not
/// at all when describe fails). Lines are kept
/// whole, with their level already applied; release() hands them over (and keeps holding new
/// ones), write_log_lines writes them as they would have been written.
class LogCapture {
public:
  LogCapture();
  ~LogCapture();  ///< stops holding; lines not released are dropped
  LogCapture(const LogCapture&) = delete;
  LogCapture& operator=(const LogCapture&) = delete;
  std::vector<std::string> release();

private:
  std::vector<std::string> lines_;
  std::vector<std::string>* previous_;
};
void write_log_lines(const std::vector<std::string>& lines);

/// Where a long loop's progress also goes, whatever the log level (the Python binding's
/// `progress=` callback): `sink(label, fraction)` at each tenth (0.1 ... 0.9) and with 1 when the
/// loop is done. A Progress takes the sink of the thread that constructs it (set there by a
/// ProgressSinkScope), so concurrent jobs on other threads keep their own; the sink may be called
/// from any of the loop's worker threads, one call at a time, fractions increasing. It must not
/// throw (anything it throws is dropped).
using ProgressSink = std::function<void(const std::string& label, double fraction)>;

/// Sets the calling thread's progress sink for its lifetime (the previous one is restored after).
class ProgressSinkScope {
public:
  explicit ProgressSinkScope(ProgressSink sink);
  ~ProgressSinkScope();
  ProgressSinkScope(const ProgressSinkScope&) = delete;
  ProgressSinkScope& operator=(const ProgressSinkScope&) = delete;

private:
  std::shared_ptr<const ProgressSink> previous_;
};

/// Progress of one long loop, printed to stderr at Info level as "<label>: 10% 20% ... done".
/// Nothing is printed for work that finishes within half a second. Thread-safe `advance`. The
/// lines go where the constructing thread's would (held by its LogCapture, if it has one), from
/// whichever of the loop's threads reports them.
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
  std::shared_ptr<const ProgressSink> sink_;  ///< the constructing thread's (ProgressSinkScope)
  std::vector<std::string>* capture_;         ///< the constructing thread's LogCapture, or null
  std::atomic<int> sunk_decile_{0};           ///< the last tenth given to the sink
  std::mutex sink_mutex_;
  void report(int decile);  ///< sink(label, decile / 10) if that tenth is new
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
