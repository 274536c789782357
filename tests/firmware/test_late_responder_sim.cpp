// Late responders never make the loop late (in-process, on the virtual bus's simulated clock):
// when every reply starts coming 3 ms late in the middle of the gait - far beyond what the
// wire budget was made for at start-up - the goals still go out every tick on time, the tick's
// reads stop where the period ends (counted as skipped), every servo is still read within its
// supervision bound, and the run finishes with exit 0 and no missed deadline. A responder
// slower than the whole period leaves nothing that fits: supervision stops the run within its
// bound (exit 3), still with no missed deadline.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>

#include "sim_fixture.hpp"

namespace snake3::app {
namespace {

using std::chrono::microseconds;
using std::chrono::milliseconds;
using namespace testing;  // sim_fixture.hpp

struct LateRun {
  int rc = -1;
  RunSummary summary;
  std::int64_t missing = 0;  // missing replies counted by the fault monitor
  testing::Csv csv;
};

// The shipped configuration for `duration_s` of gait; from gait time `from_s` on, every reply
// comes `delay` late and `also` is done to the bus (at that tick, given the bus's clock).
LateRun run_with_late_replies(hal::Nanos delay, double from_s, double duration_s,
                              const std::string& name,
                              const std::function<void(sim::VirtualBus&, hal::Nanos)>& also = {}) {
  sim::VirtualBus vb(chain_1_to_8());
  hal::NoDirectionPin pin;
  const std::string csv = temp_csv(name);
  RunOptions opt = sim_options(duration_s, csv);
  bool delayed = false;
  opt.on_tick = [&](double t) {
    if (!delayed && t >= from_s) {
      vb.delay_replies(delay);
      if (also) also(vb, vb.clock().now());
      delayed = true;
    }
  };
  Robot robot(vb.port(), vb.clock(), pin, fum_config(), opt);
  LateRun r;
  std::string err;
  r.rc = testing::run_steps(robot, err);
  EXPECT_TRUE(err.empty()) << err;
  r.summary = robot.summary();
  r.missing = robot.monitor().missing_total();
  r.csv = read_csv(csv);
  std::filesystem::remove(csv);
  return r;
}

TEST(LateResponder, Replies3msLateMidGaitNeverMakeTheLoopLate) {
  const LateRun r = run_with_late_replies(milliseconds(3), 1.0, 4.0, "late-3ms");
  EXPECT_EQ(r.rc, 0) << r.summary.fault_text;
  EXPECT_EQ(r.summary.missed_deadlines, 0);
  EXPECT_LE(r.summary.worst_late_us, 1.0);  // simulated time: no wake-up jitter
  // Full feedback does not fit any more: reads were skipped, and said so.
  EXPECT_GT(r.summary.feedback_reads_skipped, 100);
  const std::string text = format_summary(r.summary, {}, "run");
  EXPECT_NE(
      text.find("reads skipped   " + std::to_string(r.summary.feedback_reads_skipped) +
                " feedback, " + std::to_string(r.summary.torque_reads_skipped) + " Torque Enable"),
      std::string::npos)
      << text;

  // Every tick ended within its period; every servo's feedback was read again and again
  // after the replies turned late, never more than the supervision bound apart.
  const auto& c = r.csv;
  ASSERT_GT(c.rows.size(), 300U);
  const std::size_t t_col = c.col("t");
  const std::size_t tick_col = c.col("tick_us");
  for (const auto& row : c.rows) {
    EXPECT_LT(std::stod(row[tick_col]), 10'000.0) << "t " << row[t_col];
  }
  for (int j = 1; j <= 8; ++j) {
    const std::size_t pos = c.col("pos" + std::to_string(j));
    double last = 1.0;
    double worst_gap = 0;
    int reads = 0;
    for (const auto& row : c.rows) {
      const double t = std::stod(row[t_col]);
      if (t < 1.0 || row[pos].empty()) continue;
      worst_gap = std::max(worst_gap, t - last);
      last = t;
      ++reads;
    }
    EXPECT_GT(reads, 20) << "joint " << j;
    EXPECT_LE(worst_gap, 0.5) << "joint " << j;
  }
}

TEST(LateResponder, ARespondersSlowerThanThePeriodStopTheRunWithinTheSupervisionBound) {
  // 15 ms: not one read fits a 10 ms tick once the bus has learnt it.
  const LateRun r = run_with_late_replies(milliseconds(15), 1.0, 6.0, "late-15ms");
  EXPECT_EQ(r.rc, 3);
  EXPECT_EQ(r.summary.missed_deadlines, 0);
  const FaultKind k = r.summary.fault.kind;
  EXPECT_TRUE(k == FaultKind::kUnsupervised || k == FaultKind::kNoReply) << r.summary.fault_text;
  EXPECT_LE(r.summary.fault.t_s, 1.0 + 0.5 + 0.05) << r.summary.fault_text;
}

TEST(LateResponder, DroppedRepliesWhoseRetryHasNoTimeAreNotReadNeverMissing) {
  // Replies 3 ms late: a read's deadline is about 4.7 ms, so after a lost reply its quiet wait
  // and retry never fit what is left of the tick. With one reply in five lost, the rule that
  // counted such a read as a missing reply stopped this run on three in a row from one servo;
  // a read the tick had no time to retry is "not read this tick", and the servo is the first
  // one read the next tick.
  const LateRun r =
      run_with_late_replies(milliseconds(3), 0.5, 4.0, "late-3ms-drop",
                            [](sim::VirtualBus& vb, hal::Nanos) { vb.drop_replies(0.2); });
  EXPECT_EQ(r.rc, 0) << r.summary.fault_text;
  EXPECT_EQ(r.summary.missed_deadlines, 0);
  EXPECT_GT(r.summary.bus.timeouts, 50U);     // replies were lost ...
  EXPECT_GT(r.summary.bus.retries_cut, 50U);  // ... with no time to retry them ...
  EXPECT_EQ(r.missing, 0);                    // ... and none of them counted missing
  const std::string text = format_summary(r.summary, {}, "run");
  EXPECT_NE(text.find(std::to_string(r.summary.bus.retries_cut) +
                      " of them after a failed attempt whose retry had no time"),
            std::string::npos)
      << text;
}

TEST(LateResponder, AServoGoneSilentWhoseRetriesNeverFitIsAFaultWithinItsBound) {
  // The same slow link, and servo 3 stops answering: none of its reads can ever be finished
  // (retried) within a tick, so none counts missing, and supervision declares it within the
  // 0.5 s bound (exit 3 naming it), without a missed deadline.
  const LateRun r =
      run_with_late_replies(milliseconds(3), 1.0, 4.0, "late-3ms-silent",
                            [](sim::VirtualBus& vb, hal::Nanos now) { vb.silence(3, now); });
  EXPECT_EQ(r.rc, 3);
  EXPECT_EQ(r.summary.missed_deadlines, 0);
  const FaultKind k = r.summary.fault.kind;
  EXPECT_TRUE(k == FaultKind::kUnsupervised || k == FaultKind::kNoReply) << r.summary.fault_text;
  EXPECT_EQ(r.summary.fault.id, 3) << r.summary.fault_text;
  EXPECT_LE(r.summary.fault.t_s, 1.0 + 0.5 + 0.05) << r.summary.fault_text;
}

TEST(LateResponder, AServoGoneSilentOnAFastLinkIsStillAMissingReplyFault) {
  // With time for every attempt, a silent servo's reads fail all of them: three missing
  // replies in a row, exit 3 "no reply" naming it, within a few ticks.
  const LateRun r =
      run_with_late_replies(hal::Nanos{0}, 1.0, 4.0, "fast-silent",
                            [](sim::VirtualBus& vb, hal::Nanos now) { vb.silence(3, now); });
  EXPECT_EQ(r.rc, 3);
  EXPECT_EQ(r.summary.fault.kind, FaultKind::kNoReply) << r.summary.fault_text;
  EXPECT_EQ(r.summary.fault.id, 3) << r.summary.fault_text;
  EXPECT_LE(r.summary.fault.t_s, 1.0 + 0.1) << r.summary.fault_text;
  EXPECT_GE(r.missing, 3);
}

TEST(LateResponder, At400HzReplies400usSlowerDegradeTheFeedbackNotTheLoop) {
  // The start-up wire budget at 400 Hz fits 6 reads a tick; 400 us more a reply made every
  // tick overrun its 2.5 ms period (the missed-deadline budget stopped the run). Now the reads
  // that do not fit are skipped and the run finishes.
  sim::VirtualBus vb(chain_1_to_8());
  hal::NoDirectionPin pin;
  RunOptions opt = sim_options(4.0);
  bool delayed = false;
  opt.on_tick = [&](double t) {
    if (!delayed && t >= 0.5) {
      vb.delay_replies(microseconds(400));
      delayed = true;
    }
  };
  Robot robot(vb.port(), vb.clock(), pin, fum_config({"loop.rate_hz=400"}), opt);
  std::string err;
  EXPECT_EQ(testing::run_steps(robot, err), 0) << err << robot.summary().fault_text;
  EXPECT_EQ(robot.summary().missed_deadlines, 0);
  EXPECT_GT(robot.summary().feedback_reads_skipped, 0);
}

}  // namespace
}  // namespace snake3::app
