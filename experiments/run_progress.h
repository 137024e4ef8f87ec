#pragma once

// The progress of a run of experiments/runner.h (docs/running.md "Order and
// progress"), internal to the runner: on a terminal a bar with the remaining
// time (RemainingTimeEstimate over the tasks' expected costs) and, under it,
// one line per task running for more than kShowAfterS with what its method
// last reported (ProgressSink, core/plugins.h); without a terminal one line
// per task done, and a line per long task every kPlainEveryS. Failures
// always. Nothing here reaches a result.

#include <chrono>
#include <cstddef>
#include <mutex>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "core/plugins.h"
#include "experiments/experiment.h"
#include "experiments/runner.h"
#include "results/hdf5_store.h"

namespace hb {

// Seconds as m:ss.
std::string MinutesSeconds(double s);

class RunProgress {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr double kShowAfterS = 2;      // a task's own line from then on
  static constexpr double kRedrawEveryS = 0.2;  // terminal redraws at most this often
  static constexpr double kPlainEveryS = 30;    // plain lines of a long task

  // costs[i]: task i's expected cost (ExpectedRunCosts), in the order the
  // tasks are given to Start and Done. `enabled` false: failures only.
  RunProgress(std::vector<double> costs, int jobs, bool enabled, std::ostream& log);
  ~RunProgress();
  RunProgress(const RunProgress&) = delete;
  RunProgress& operator=(const RunProgress&) = delete;

  // Task i (of the costs given) starts; returns the sink its method reports to.
  ProgressSink* Start(size_t i, const TaskSpec& t);
  void Done(size_t i, const TaskSpec& t, const TaskRecord& r);
  int done() const { return done_; }
  int failed() const { return failed_; }
  double Elapsed() const { return Seconds(Clock::now()); }

 private:
  class TaskSink : public ProgressSink {
   public:
    TaskSink() = default;
    TaskSink(RunProgress* progress, size_t task) : progress_(progress), task_(task) {}
    void Report(std::string_view stage, int iteration, int max_iterations, double cost) override {
      if (progress_) progress_->Report(task_, stage, iteration, max_iterations, cost);
    }

   private:
    RunProgress* progress_ = nullptr;
    size_t task_ = 0;
  };

  struct Running {
    TaskSink sink;
    bool active = false;
    Clock::time_point started, last_plain;
    std::string label;  // trial detector method
    std::string stage;  // "" until the method reports
    int iteration = 0, max_iterations = 0;
    double cost = 0;
  };

  double Seconds(Clock::time_point t) const {
    return std::chrono::duration<double>(t - start_).count();
  }
  void Report(size_t i, std::string_view stage, int iteration, int max_iterations, double cost);
  // "two_stage: IK 120/300, cost 0.0123"
  static std::string TaskLine(const Running& r);
  // Redraws the bar and the running tasks' lines under it, leaving the
  // cursor on the bar's line (mutex held, terminal only).
  void Draw();

  const size_t total_;
  const bool enabled_, tty_;
  std::ostream& log_;
  const Clock::time_point start_;
  std::mutex mutex_;
  std::vector<Running> running_;  // by task index; active while it runs
  RemainingTimeEstimate estimate_;
  int done_ = 0, failed_ = 0;
  int drawn_lines_ = 0;  // task lines under the bar on the terminal
  double last_draw_s_ = -1;
};

}  // namespace hb
