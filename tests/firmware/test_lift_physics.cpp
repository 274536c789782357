// The head lift through `snake3 run`: `maneuvers:` lifts two links on the physics body, holds
// them and lowers them back into the wave with no fault; the summary's line says when it was
// held and what the servos measured (the holding joint at the lift's angle, the links ahead of
// it straight, the head tip clear of the floor on the physics body). A lift beyond the limits is
// exit 4 before any byte is sent, naming the limit and the most links this body lifts.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include "cli/cli.hpp"
#include "cli/exit_codes.hpp"
#include "commands/command.hpp"
#include "run/runtime.hpp"
#include "sim_fixture.hpp"

namespace snake3::app {
namespace {

struct Cli {
  int code = -1;
  std::string out, err;
};

Cli run_cli_capture(std::vector<std::string> args) {
  constexpr std::array<AddCommand, 1> kRunOnly{add_run};
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  Cli r;
  r.code = run_cli(args, kRunOnly, "test");
  r.out = ::testing::internal::GetCapturedStdout();
  r.err = ::testing::internal::GetCapturedStderr();
  return r;
}

std::vector<std::string> run_args(const std::string& maneuvers, double duration_s,
                                  const char* backend) {
  return {"run",
          "--config",
          std::string(SNAKE3_SOURCE_DIR) + "/configs/fum-snake3.yaml",
          "--sim",
          "--set",
          std::string("sim.backend=") + backend,
          "--set",
          "limits.torque_margin=0.2",
          "--set",
          "maneuvers=[" + maneuvers + "]",
          "--duration",
          std::to_string(duration_s)};
}

TEST(LiftPhysics, TwoLinksAreHeldLiftedAndLoweredWithNoFault) {
  const Cli r = run_cli_capture(
      run_args("{lift_head: {at: 1.0, links: 2, ramp: 1.0}}, {lower_head: {at: 4.5, ramp: 1.0}}",
               7.0, "physics"));
  ASSERT_EQ(r.code, kExitOk) << r.out << r.err;
  const auto at = r.out.find("head lift       maneuvers[0]: 2 links at 30 deg from 1.00 s, held ");
  ASSERT_NE(at, std::string::npos) << r.out;
  double from = 0, to = 0, dur = 0, lo = 0, hi = 0, straight = 0;
  int joint = 0;
  ASSERT_EQ(std::sscanf(r.out.c_str() + at,
                        "head lift       maneuvers[0]: 2 links at 30 deg from 1.00 s, held "
                        "%lf..%lf s (%lf s): joint %d measured %lf..%lf deg, joints 1..1 within "
                        "%lf deg of straight",
                        &from, &to, &dur, &joint, &lo, &hi, &straight),
            7)
      << r.out.substr(at);
  EXPECT_NEAR(from, 2.0, 0.05);
  EXPECT_NEAR(to, 4.5, 0.05);
  EXPECT_EQ(joint, 2);
  EXPECT_GT(lo, 25.0);  // the holding joint at the lift's 30 deg while it is held
  EXPECT_LT(hi, 35.0);
  EXPECT_LT(straight, 5.0);
  EXPECT_NE(r.out.find("; lowered from 4.50 s"), std::string::npos) << r.out;
  // The physics body: the head tip and the lifted links clear of the floor all through the hold.
  const auto ph = r.out.find("physics: head lift maneuvers[0]: over the hold the head tip ");
  ASSERT_NE(ph, std::string::npos) << r.out;
  double head_min = 0, lifted_min = 0;
  ASSERT_EQ(
      std::sscanf(r.out.c_str() + ph,
                  "physics: head lift maneuvers[0]: over the hold the head tip %lf m", &head_min),
      1);
  const auto lm = r.out.find("the lifted links at least ", ph);
  ASSERT_NE(lm, std::string::npos);
  ASSERT_EQ(std::sscanf(r.out.c_str() + lm, "the lifted links at least %lf m", &lifted_min), 1);
  EXPECT_GT(head_min, 0.05);    // planned 0.074 m
  EXPECT_GT(lifted_min, 0.02);  // planned 0.037 m (joint 1)
}

TEST(LiftPhysics, ALiftBeyondTheLimitsIsRefusedBeforeAnyByteIsSent) {
  sim::VirtualBus vb(testing::chain_1_to_8());
  hal::NoDirectionPin pin;
  Robot robot(vb.port(), vb.clock(), pin,
              testing::fum_config(
                  {"limits.torque_margin=0.2", "maneuvers=[{lift_head: {at: 1.0, links: 5}}]"}),
              testing::sim_options(4.0));
  const auto st = robot.plan_gait();
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().exit_code, kExitRefused);
  EXPECT_NE(st.error().message.find("maneuvers[0].lift_head 5 links at 30 deg: clearance"),
            std::string::npos)
      << st.error().message;
  EXPECT_NE(st.error().message.find("the most links this body lifts at 30 deg within the limits "
                                    "is 4"),
            std::string::npos)
      << st.error().message;
  sim::VirtualBus vb2(testing::chain_1_to_8());
  Robot again(vb2.port(), vb2.clock(), pin,
              testing::fum_config(
                  {"limits.torque_margin=0.2", "maneuvers=[{lift_head: {at: 1.0, links: 5}}]"}),
              testing::sim_options(4.0));
  EXPECT_EQ(again.run(), kExitRefused);
  EXPECT_EQ(vb2.chain().stats().packets_in, 0U);  // nothing reached the bus
}

}  // namespace
}  // namespace snake3::app
