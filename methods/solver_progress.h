#pragma once

// A Ceres iteration callback that passes a solve's iterations and cost to a
// ProgressSink (core/plugins.h), so that a long Ceres fit shows its progress
// under the runner's bar. It only reads the iteration summary and always
// returns SOLVER_CONTINUE: the solve's numbers are the same with it or
// without it (Ceres's update_state_every_iteration stays off).
//
//   SolverProgress progress(input.progress, "bspline: LM", options.max_num_iterations);
//   progress.AddTo(&solver_options);   // no-op without a sink
//   ceres::Solve(solver_options, &problem, &summary);

#include <ceres/iteration_callback.h>
#include <ceres/solver.h>

#include <string>
#include <utility>

#include "core/plugins.h"

namespace hb {

class SolverProgress : public ceres::IterationCallback {
 public:
  // `sink` may be null (then AddTo adds nothing); it and this object must
  // outlive the solve.
  SolverProgress(ProgressSink* sink, std::string stage, int max_iterations)
      : sink_(sink), stage_(std::move(stage)), max_iterations_(max_iterations) {}

  // Adds this callback to `options` when there is a sink.
  void AddTo(ceres::Solver::Options* options) {
    if (sink_) options->callbacks.push_back(this);
  }

  // Ceres numbers its iterations from 0 (the starting point) to
  // max_num_iterations, as ProgressSink does.
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    ReportProgress(sink_, stage_, summary.iteration, max_iterations_, summary.cost);
    return ceres::SOLVER_CONTINUE;
  }

 private:
  ProgressSink* sink_;
  std::string stage_;
  int max_iterations_;
};

}  // namespace hb
