#include "daemon/budget.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/common/options.h"

namespace edgecarve {

void BudgetPolicyOptions::Check() const {
  if (!(std::isfinite(period_smoothing) && period_smoothing > 0.0 && period_smoothing <= 1.0)) {
    throw BadOption("period_smoothing", period_smoothing, "must be in (0, 1]");
  }
  if (!(std::isfinite(frontend_share_step) && frontend_share_step >= 0.0)) {
    throw BadOption("frontend_share_step", frontend_share_step, "must be >= 0");
  }
  if (!(std::isfinite(frontend_share_min) && frontend_share_min > 0.0 &&
        frontend_share_min <= 1.0)) {
    throw BadOption("frontend_share_min", frontend_share_min, "must be in (0, 1]");
  }
  if (keyframe_queue_base < 1)
    throw BadOption("keyframe_queue_base", keyframe_queue_base, "must be >= 1");
  if (lossless_queue < 1) throw BadOption("lossless_queue", lossless_queue, "must be >= 1");
  if (mesh_refresh_ns <= 0) throw BadOption("mesh_refresh_ns", mesh_refresh_ns, "must be > 0");
}

DurationNs FrontendBudgetNs(const BudgetPolicyOptions& policy, DurationNs budget_ns, int level) {
  if (budget_ns <= 0) return 0;
  const double share =
      std::max(policy.frontend_share_min, 1.0 - policy.frontend_share_step * level);
  return static_cast<DurationNs>(static_cast<double>(budget_ns) * share);
}

std::size_t MaxWaitingUpdates(const BudgetPolicyOptions& policy, DurationNs budget_ns, int level) {
  if (budget_ns <= 0) return policy.lossless_queue;
  return policy.keyframe_queue_base + static_cast<std::size_t>(std::max(level, 0));
}

BudgetController::BudgetController(const BudgetOptions& options, const BudgetPolicyOptions& policy)
    : options_(options), policy_(policy) {
  options_.Check();
  policy_.Check();
}

DurationNs BudgetController::BeginFrame(TimestampNs frame_time_ns, bool lossless) {
  // The period is measured even when lossless, so that the estimate is
  // ready should the budget ever apply.
  if (previous_frame_time_ != 0 && frame_time_ns > previous_frame_time_) {
    const double period = static_cast<double>(frame_time_ns - previous_frame_time_);
    const double w = policy_.period_smoothing;
    period_estimate_ns_ =
        period_estimate_ns_ == 0.0 ? period : (1.0 - w) * period_estimate_ns_ + w * period;
  }
  previous_frame_time_ = frame_time_ns;
  if (lossless) return 0;
  return options_.frame_budget_ms > 0
             ? static_cast<DurationNs>(options_.frame_budget_ms * kNanosPerMilli)
             : static_cast<DurationNs>(period_estimate_ns_);
}

BudgetController::Outcome BudgetController::EndFrame(DurationNs elapsed_ns, DurationNs budget_ns) {
  Outcome outcome;
  if (budget_ns <= 0) return outcome;
  if (elapsed_ns > budget_ns) {
    outcome.overrun = true;
    within_in_a_row_ = 0;
    if (++overruns_in_a_row_ >= options_.degrade_after && level_ < options_.max_level) {
      ++level_;
      overruns_in_a_row_ = 0;
      outcome.change = Change::kDegraded;
    }
  } else {
    overruns_in_a_row_ = 0;
    if (++within_in_a_row_ >= options_.recover_after && level_ > 0) {
      --level_;
      within_in_a_row_ = 0;
      outcome.change = Change::kRecovered;
    }
  }
  return outcome;
}

}  // namespace edgecarve
