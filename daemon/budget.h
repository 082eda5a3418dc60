// The daemon's per-frame budget policy, in one place (docs/DAEMON.md,
// "Budget").
//
// The core thread gives every frame a budget: the configured
// budget.frame_budget_ms, else the camera period measured from the frame
// timestamps (an exponential moving average), else none (lossless replay).
// A frame that takes longer than its budget is an overrun. After
// degrade_after overruns in a row the degradation level rises one step (up
// to max_level); after recover_after frames within budget in a row it falls
// one step. At level L the map builder gives the front-end
// max(frontend_share_min, 1 - frontend_share_step * L) of the budget and
// lets up to keyframe_queue_base + L keyframe updates wait for the back-end.
//
// Threading: a BudgetController belongs to the core thread; the free
// functions below are pure and may be called from any thread.
#pragma once

#include <cstddef>
#include <string>

#include "core/common/time.h"
#include "daemon/options.h"

namespace edgecarve {

// The fixed numbers of the policy; the configurable ones are BudgetOptions
// (daemon/options.h, YAML section `budget`).
struct BudgetPolicyOptions {
  // Weight of the newest frame period in the moving average of the camera
  // period (the budget when frame_budget_ms is 0). Dimensionless, in (0, 1].
  double period_smoothing = 0.1;
  // The front-end's share of the frame budget falls by this much per
  // degradation level (fraction of the budget per level, >= 0) ...
  double frontend_share_step = 0.15;
  // ... but never below this (fraction of the budget, in (0, 1]).
  double frontend_share_min = 0.4;
  // Keyframe updates that may wait for the back-end at level 0; one more per
  // level (updates, >= 1). A further update makes the core thread wait.
  std::size_t keyframe_queue_base = 1;
  // Keyframe updates that may wait when there is no budget (lossless; >= 1).
  std::size_t lossless_queue = 2;
  // While updates wait, the live mesh is re-extracted at least this often
  // (nanoseconds, > 0); otherwise after every update.
  DurationNs mesh_refresh_ns = 1'000'000'000;

  void Check() const;  // throws OptionError
};

// The front-end's part of a frame budget at a degradation level; 0 when
// budget_ns <= 0 (no budget).
DurationNs FrontendBudgetNs(const BudgetPolicyOptions& policy, DurationNs budget_ns, int level);

// How many keyframe updates may wait for the back-end, counting the one
// being queued.
std::size_t MaxWaitingUpdates(const BudgetPolicyOptions& policy, DurationNs budget_ns, int level);

// The degradation state machine of the core thread.
class BudgetController {
 public:
  // Throws OptionError when either Check() fails.
  BudgetController(const BudgetOptions& options, const BudgetPolicyOptions& policy);

  // Before processing a frame that has a pose: updates the period estimate
  // from the frame time and returns the frame's budget (0 when lossless).
  DurationNs BeginFrame(TimestampNs frame_time_ns, bool lossless);

  enum class Change { kNone, kDegraded, kRecovered };
  struct Outcome {
    bool overrun = false;
    Change change = Change::kNone;
  };
  // After the frame: `elapsed_ns` against the budget BeginFrame returned.
  // A frame without a budget changes nothing.
  Outcome EndFrame(DurationNs elapsed_ns, DurationNs budget_ns);

  int level() const { return level_; }
  double period_estimate_ns() const { return period_estimate_ns_; }
  const BudgetPolicyOptions& policy() const { return policy_; }

 private:
  BudgetOptions options_;
  BudgetPolicyOptions policy_;
  TimestampNs previous_frame_time_ = 0;
  double period_estimate_ns_ = 0.0;  // 0 until two frames were seen
  int overruns_in_a_row_ = 0;
  int within_in_a_row_ = 0;
  int level_ = 0;
};

}  // namespace edgecarve
