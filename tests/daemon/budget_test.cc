#include "daemon/budget.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "core/common/options.h"

namespace edgecarve {
namespace {

constexpr DurationNs kMs = kNanosPerMilli;
constexpr TimestampNs kT0 = 1'600'000'000'000'000'000;

BudgetOptions Fixed(double budget_ms) {
  BudgetOptions options;
  options.frame_budget_ms = budget_ms;
  options.degrade_after = 2;
  options.recover_after = 3;
  options.max_level = 2;
  return options;
}

// Runs one frame of `elapsed_ms` at time t; returns the outcome.
BudgetController::Outcome Frame(BudgetController* c, TimestampNs t, DurationNs elapsed_ms) {
  const DurationNs budget = c->BeginFrame(t, false);
  return c->EndFrame(elapsed_ms * kMs, budget);
}

TEST(BudgetController, OverrunStreaksRaiseTheLevelUpToMax) {
  BudgetController c(Fixed(10.0), BudgetPolicyOptions());
  TimestampNs t = kT0;
  auto o = Frame(&c, t += 100 * kMs, 20);
  EXPECT_TRUE(o.overrun);
  EXPECT_EQ(o.change, BudgetController::Change::kNone);
  EXPECT_EQ(c.level(), 0);
  o = Frame(&c, t += 100 * kMs, 20);
  EXPECT_EQ(o.change, BudgetController::Change::kDegraded);
  EXPECT_EQ(c.level(), 1);
  // The streak restarts after each step.
  EXPECT_EQ(Frame(&c, t += 100 * kMs, 20).change, BudgetController::Change::kNone);
  EXPECT_EQ(Frame(&c, t += 100 * kMs, 20).change, BudgetController::Change::kDegraded);
  EXPECT_EQ(c.level(), 2);
  // max_level holds.
  for (int i = 0; i < 6; ++i) EXPECT_TRUE(Frame(&c, t += 100 * kMs, 20).overrun);
  EXPECT_EQ(c.level(), 2);
}

TEST(BudgetController, AFrameWithinBudgetBreaksAnOverrunStreak) {
  BudgetController c(Fixed(10.0), BudgetPolicyOptions());
  TimestampNs t = kT0;
  for (int i = 0; i < 5; ++i) {
    EXPECT_TRUE(Frame(&c, t += 100 * kMs, 11).overrun);
    EXPECT_FALSE(Frame(&c, t += 100 * kMs, 10).overrun);  // equal to the budget: within
  }
  EXPECT_EQ(c.level(), 0);
}

TEST(BudgetController, WithinBudgetStreaksLowerTheLevel) {
  BudgetController c(Fixed(10.0), BudgetPolicyOptions());
  TimestampNs t = kT0;
  for (int i = 0; i < 4; ++i) Frame(&c, t += 100 * kMs, 20);
  ASSERT_EQ(c.level(), 2);
  EXPECT_EQ(Frame(&c, t += 100 * kMs, 5).change, BudgetController::Change::kNone);
  EXPECT_EQ(Frame(&c, t += 100 * kMs, 5).change, BudgetController::Change::kNone);
  EXPECT_EQ(Frame(&c, t += 100 * kMs, 5).change, BudgetController::Change::kRecovered);
  EXPECT_EQ(c.level(), 1);
  // An overrun in the middle restarts the recovery streak.
  Frame(&c, t += 100 * kMs, 5);
  Frame(&c, t += 100 * kMs, 5);
  Frame(&c, t += 100 * kMs, 20);
  EXPECT_EQ(c.level(), 1);
  for (int i = 0; i < 3; ++i) Frame(&c, t += 100 * kMs, 5);
  EXPECT_EQ(c.level(), 0);
  // Level 0 is the floor.
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(Frame(&c, t += 100 * kMs, 5).change, BudgetController::Change::kNone);
  }
  EXPECT_EQ(c.level(), 0);
}

TEST(BudgetController, MeasuredPeriodIsAMovingAverage) {
  BudgetController c(Fixed(0.0), BudgetPolicyOptions());
  EXPECT_EQ(c.BeginFrame(kT0, false), 0);                      // no period yet: no budget
  EXPECT_EQ(c.BeginFrame(kT0 + 100 * kMs, false), 100 * kMs);  // the first period as is
  // Then 0.9 * estimate + 0.1 * newest period.
  EXPECT_EQ(c.BeginFrame(kT0 + 300 * kMs, false), 110 * kMs);
  EXPECT_DOUBLE_EQ(c.period_estimate_ns(), 110.0 * kMs);
  EXPECT_EQ(c.BeginFrame(kT0 + 300 * kMs, false), 110 * kMs);  // same time: unchanged
  EXPECT_EQ(c.BeginFrame(kT0 + 200 * kMs, false), 110 * kMs);  // back in time: unchanged
  // The estimate keeps following a lossless run; its frames get no budget.
  EXPECT_EQ(c.BeginFrame(kT0 + 310 * kMs, true), 0);
  EXPECT_DOUBLE_EQ(c.period_estimate_ns(), 0.9 * 110.0 * kMs + 0.1 * 110.0 * kMs);

  BudgetPolicyOptions fast;
  fast.period_smoothing = 0.5;
  BudgetController d(Fixed(0.0), fast);
  d.BeginFrame(kT0, false);
  d.BeginFrame(kT0 + 100 * kMs, false);
  EXPECT_EQ(d.BeginFrame(kT0 + 300 * kMs, false), 150 * kMs);
}

TEST(BudgetController, ConfiguredBudgetWinsAndNoBudgetChangesNothing) {
  BudgetController c(Fixed(25.0), BudgetPolicyOptions());
  EXPECT_EQ(c.BeginFrame(kT0, false), 25 * kMs);
  EXPECT_EQ(c.BeginFrame(kT0 + 100 * kMs, false), 25 * kMs);
  EXPECT_EQ(c.BeginFrame(kT0 + 200 * kMs, true), 0);
  for (int i = 0; i < 5; ++i) {
    const auto o = c.EndFrame(1000 * kMs, 0);
    EXPECT_FALSE(o.overrun);
    EXPECT_EQ(o.change, BudgetController::Change::kNone);
  }
  EXPECT_EQ(c.level(), 0);
}

TEST(BudgetPolicy, FrontendShareFallsPerLevelToItsFloor) {
  const BudgetPolicyOptions p;
  EXPECT_EQ(FrontendBudgetNs(p, 100 * kMs, 0), 100 * kMs);
  EXPECT_EQ(FrontendBudgetNs(p, 100 * kMs, 1), 85 * kMs);
  EXPECT_EQ(FrontendBudgetNs(p, 100 * kMs, 2), 70 * kMs);
  EXPECT_EQ(FrontendBudgetNs(p, 100 * kMs, 4), 40 * kMs);
  EXPECT_EQ(FrontendBudgetNs(p, 100 * kMs, 8), 40 * kMs);  // floor
  EXPECT_EQ(FrontendBudgetNs(p, 0, 3), 0);                 // no budget
}

TEST(BudgetPolicy, WaitingUpdatesGrowWithTheLevel) {
  const BudgetPolicyOptions p;
  EXPECT_EQ(MaxWaitingUpdates(p, 100 * kMs, 0), 1u);
  EXPECT_EQ(MaxWaitingUpdates(p, 100 * kMs, 3), 4u);
  EXPECT_EQ(MaxWaitingUpdates(p, 0, 0), 2u);  // lossless
  EXPECT_EQ(MaxWaitingUpdates(p, 0, 3), 2u);
}

TEST(BudgetPolicy, CheckNamesTheBadField) {
  EXPECT_EQ(CheckMessage(BudgetPolicyOptions()), "");
  BudgetPolicyOptions p;
  p.period_smoothing = 0.0;
  EXPECT_NE(CheckMessage(p).find("period_smoothing"), std::string::npos);
  p = {};
  p.frontend_share_min = 1.5;
  EXPECT_NE(CheckMessage(p).find("frontend_share_min"), std::string::npos);
  p = {};
  p.frontend_share_step = -0.1;
  EXPECT_NE(CheckMessage(p).find("frontend_share_step"), std::string::npos);
  p = {};
  p.keyframe_queue_base = 0;
  EXPECT_NE(CheckMessage(p).find("keyframe_queue_base"), std::string::npos);
  p = {};
  p.lossless_queue = 0;
  EXPECT_NE(CheckMessage(p).find("lossless_queue"), std::string::npos);
  p = {};
  p.mesh_refresh_ns = 0;
  EXPECT_NE(CheckMessage(p).find("mesh_refresh_ns"), std::string::npos);
  EXPECT_THROW(BudgetController(BudgetOptions(), p), OptionError);
  BudgetOptions bad;
  bad.degrade_after = 0;
  EXPECT_THROW(BudgetController(bad, BudgetPolicyOptions()), OptionError);
}

}  // namespace
}  // namespace edgecarve
