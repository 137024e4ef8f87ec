#include "experiments/run_progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.h"

namespace hb {

std::string MinutesSeconds(double s) {
  const int total = static_cast<int>(s + 0.5);
  return StrCat(total / 60, ":", total % 60 < 10 ? "0" : "", total % 60);
}

RunProgress::RunProgress(std::vector<double> costs, int jobs, bool enabled, std::ostream& log)
    : total_(costs.size()), enabled_(enabled), tty_(enabled && isatty(fileno(stderr))),
      log_(log), start_(Clock::now()), running_(costs.size()),
      estimate_(std::move(costs), jobs) {
  for (size_t i = 0; i < running_.size(); ++i) running_[i].sink = TaskSink(this, i);
}

RunProgress::~RunProgress() {
  if (!tty_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  Draw();
  std::fprintf(stderr, "\n");
}

ProgressSink* RunProgress::Start(size_t i, const TaskSpec& t) {
  std::lock_guard<std::mutex> lock(mutex_);
  Running& r = running_[i];
  r.active = true;
  r.started = Clock::now();
  r.last_plain = r.started;
  r.label = StrCat(t.trial_id, " ", t.detector->name, " ", t.method->name);
  estimate_.Start(i, Seconds(r.started));
  return &r.sink;
}

void RunProgress::Done(size_t i, const TaskSpec& t, const TaskRecord& r) {
  std::lock_guard<std::mutex> lock(mutex_);
  const int n = ++done_;
  if (r.status != "ok") ++failed_;
  running_[i].active = false;
  estimate_.Finish(i, Elapsed());
  if (r.status != "ok")
    log_ << (tty_ ? "\r\033[J" : "") << "task " << t.id << " (" << t.trial_id << " "
         << r.detector << " " << r.method << ") failed: " << r.error << "\n";
  if (tty_) {
    Draw();
  } else if (enabled_) {
    log_ << "[" << n << "/" << total_ << "] " << t.trial_id << " " << r.detector << " "
         << r.method << ": " << r.status << " ("
         << FormatDouble(std::round(r.wall_seconds * 100) / 100) << " s)\n";
  }
}

void RunProgress::Report(size_t i, std::string_view stage, int iteration, int max_iterations,
                         double cost) {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  Running& r = running_[i];
  if (!r.active) return;
  if (r.stage != stage) r.stage.assign(stage.data(), stage.size());
  r.iteration = iteration;
  r.max_iterations = max_iterations;
  r.cost = cost;
  const Clock::time_point now = Clock::now();
  if (tty_) {
    if (Seconds(now) - last_draw_s_ >= kRedrawEveryS) Draw();
  } else if (std::chrono::duration<double>(now - r.last_plain).count() >= kPlainEveryS) {
    r.last_plain = now;
    log_ << "  " << r.label << ": " << TaskLine(r) << "\n";
  }
}

std::string RunProgress::TaskLine(const Running& r) {
  std::string line = r.stage + " " + std::to_string(r.iteration);
  if (r.max_iterations > 0) line += "/" + std::to_string(r.max_iterations);
  if (std::isfinite(r.cost)) {
    char cost[32];
    std::snprintf(cost, sizeof cost, "%.4g", r.cost);
    line += StrCat(", cost ", cost);
  }
  return line;
}

void RunProgress::Draw() {
  const double elapsed = Elapsed();
  last_draw_s_ = elapsed;
  const double remaining = estimate_.Remaining(elapsed);
  const int width = 30;
  const int filled = total_ ? static_cast<int>(width * done_ / total_) : width;
  std::string out = StrCat("\r\033[K[", std::string(filled, '#'), std::string(width - filled, ' '),
                           "] ", done_, "/", total_, " tasks, ", failed_, " failed, elapsed ",
                           MinutesSeconds(elapsed), ", remaining ~",
                           remaining < 0 ? std::string("?") : MinutesSeconds(remaining), " ");
  int lines = 0;
  const Clock::time_point now = Clock::now();
  for (const Running& r : running_) {
    if (!r.active || r.stage.empty() ||
        std::chrono::duration<double>(now - r.started).count() < kShowAfterS)
      continue;
    std::string line = StrCat("  ", r.label, ": ", TaskLine(r));
    if (line.size() > 120) line.resize(120);
    out += "\n\033[K" + line;
    ++lines;
  }
  for (int k = lines; k < drawn_lines_; ++k) out += "\n\033[K";
  const int down = std::max(lines, drawn_lines_);
  if (down > 0) out += StrCat("\033[", down, "A");
  drawn_lines_ = lines;
  std::fputs(out.c_str(), stderr);
  std::fflush(stderr);
}

}  // namespace hb
