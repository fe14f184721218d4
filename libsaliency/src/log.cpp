#include <meshsal/log.h>

#include <cstdio>
#include <mutex>

namespace meshsal {
namespace {
std::atomic<int> g_level{static_cast<int>(LogLevel::Warning)};
std::mutex g_mutex;
thread_local std::shared_ptr<const ProgressSink> t_sink;  // ProgressSinkScope
thread_local std::vector<std::string>* t_capture = nullptr;  // LogCapture

void write_line(const std::string& line) {
  std::lock_guard<std::mutex> lock(g_mutex);
  std::fputs(line.c_str(), stderr);
  std::fputc('\n', stderr);
  std::fflush(stderr);
}

// to `capture` (a LogCapture's lines) when there is one, else to stderr; the lock because a
// Progress reports from its loop's worker threads into its constructing thread's capture
void emit_to(std::vector<std::string>* capture, const std::string& line) {
  if (capture) {
    std::lock_guard<std::mutex> lock(g_mutex);
    capture->push_back(line);
  } else {
    write_line(line);
  }
}

void emit(const std::string& line) { emit_to(t_capture, line); }
}  // namespace

LogCapture::LogCapture() : previous_(t_capture) { t_capture = &lines_; }
LogCapture::~LogCapture() { t_capture = previous_; }
std::vector<std::string> LogCapture::release() {
  std::lock_guard<std::mutex> lock(g_mutex);
  std::vector<std::string> out;
  out.swap(lines_);
  return out;
}

void write_log_lines(const std::vector<std::string>& lines) {
  for (const std::string& line : lines) write_line(line);
}

void set_log_level(LogLevel level) { g_level = static_cast<int>(level); }
LogLevel log_level() { return static_cast<LogLevel>(g_level.load()); }

void log_warning(const std::string& m) {
  if (g_level >= static_cast<int>(LogLevel::Warning)) emit("meshsal: warning: " + m);
}
void log_info(const std::string& m) {
  if (g_level >= static_cast<int>(LogLevel::Info)) emit("meshsal: " + m);
}
void log_debug(const std::string& m) {
  if (g_level >= static_cast<int>(LogLevel::Debug)) emit("meshsal: " + m);
}

ProgressSinkScope::ProgressSinkScope(ProgressSink sink) : previous_(std::move(t_sink)) {
  if (sink) t_sink = std::make_shared<const ProgressSink>(std::move(sink));
}

ProgressSinkScope::~ProgressSinkScope() { t_sink = std::move(previous_); }

Progress::Progress(std::string label, std::size_t total)
    : label_(std::move(label)), total_(total), start_(std::chrono::steady_clock::now()), sink_(t_sink),
      capture_(t_capture) {}

Progress::~Progress() {
  if (printed_decile_ > 0) emit_to(capture_, "meshsal: " + label_ + ": done");
  if (sink_ && total_ > 0) report(10);
}

void Progress::report(int decile) {
  std::lock_guard<std::mutex> lock(sink_mutex_);
  if (decile <= sunk_decile_.load()) return;
  sunk_decile_ = decile;
  try {
    (*sink_)(label_, decile / 10.0);
  } catch (...) {
    // a sink must not throw; a loop's progress is no reason to fail it
  }
}

void Progress::advance(std::size_t n) {
  std::size_t done = done_.fetch_add(n) + n;
  if (total_ == 0 || (!sink_ && g_level < static_cast<int>(LogLevel::Info))) return;
  int decile = static_cast<int>(10 * done / total_);
  if (sink_ && decile < 10 && decile > sunk_decile_.load(std::memory_order_relaxed)) report(decile);
  if (g_level < static_cast<int>(LogLevel::Info)) return;
  int seen = printed_decile_.load();
  if (decile <= seen || decile >= 10) return;
  double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (elapsed < 0.5) return;
  if (printed_decile_.compare_exchange_strong(seen, decile))
    emit_to(capture_, "meshsal: " + label_ + ": " + std::to_string(decile * 10) + "%");
}

}  // namespace meshsal

#include <meshsal/version.h>
namespace meshsal {
const char* version() { return MESHSAL_VERSION; }
}  // namespace meshsal
