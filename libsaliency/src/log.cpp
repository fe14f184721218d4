#include <meshsal/log.h>

#include <cstdio>
#include <mutex>

namespace meshsal {
namespace {
std::atomic<int> g_level{static_cast<int>(LogLevel::Warning)};
std::mutex g_mutex;

void emit(const std::string& line) {
  std::lock_guard<std::mutex> lock(g_mutex);
  std::fputs(line.c_str(), stderr);
  std::fputc('\n', stderr);
  std::fflush(stderr);
}
}  // namespace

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

Progress::Progress(std::string label, std::size_t total)
    : label_(std::move(label)), total_(total), start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() {
  if (printed_decile_ > 0) emit("meshsal: " + label_ + ": done");
}

void Progress::advance(std::size_t n) {
  std::size_t done = done_.fetch_add(n) + n;
  if (total_ == 0 || g_level < static_cast<int>(LogLevel::Info)) return;
  int decile = static_cast<int>(10 * done / total_);
  int seen = printed_decile_.load();
  if (decile <= seen || decile >= 10) return;
  double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (elapsed < 0.5) return;
  if (printed_decile_.compare_exchange_strong(seen, decile))
    emit("meshsal: " + label_ + ": " + std::to_string(decile * 10) + "%");
}

}  // namespace meshsal

#include <meshsal/version.h>
namespace meshsal {
const char* version() { return MESHSAL_VERSION; }
}  // namespace meshsal
