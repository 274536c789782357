// The words of a fault: a bus fault names what the bus found, and the port's last error only
// when the port is what failed.
#include <gtest/gtest.h>

#include "run/fault_policy.hpp"

namespace snake3::app {
namespace {

using namespace std::chrono_literals;

Fault bus_fault(dxl::BusError e) {
  Fault f;
  f.kind = FaultKind::kBusError;
  f.code = static_cast<int>(e);
  f.t_s = 1.25;
  return f;
}

TEST(FaultText, ALateEchoIsNotCalledAClosedPort) {
  FaultContext ctx;
  // What Bus::last_port_error() says of a port that never failed.
  ctx.port_error = hal::to_string(hal::SerialError::kNotOpen);
  dxl::EchoFault e;
  e.instruction = dxl::Instruction::kSyncWrite;
  e.sent = 48;
  e.heard = 12;
  e.waited = 980us;
  ctx.echo_error = describe_echo_fault(e);
  const std::string text = describe_fault(bus_fault(dxl::BusError::kCollision), ctx);
  EXPECT_EQ(text.find(ctx.port_error), std::string::npos) << text;
  EXPECT_NE(text.find("bus collision (echo mismatch)"), std::string::npos) << text;
  EXPECT_NE(text.find("12 of 48 bytes of the SYNC_WRITE's echo heard back by its deadline, 980 us"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("late echo"), std::string::npos) << text;
}

TEST(FaultText, ACorruptedEchoNamesTheByte) {
  dxl::EchoFault e;
  e.instruction = dxl::Instruction::kPing;
  e.sent = 6;
  e.heard = 6;
  e.mismatch_at = 4;
  e.sent_byte = 0x01;
  e.heard_byte = 0x00;
  EXPECT_EQ(describe_echo_fault(e),
            "byte 5 of 6 of the PING's echo heard back as 0x00 where 0x01 was sent");
}

TEST(FaultText, APortFaultNamesThePortsError) {
  FaultContext ctx;
  ctx.port_error = hal::to_string(hal::SerialError::kIo);
  const std::string text = describe_fault(bus_fault(dxl::BusError::kPort), ctx);
  EXPECT_NE(text.find(std::string("serial port error (") + ctx.port_error + ")"), std::string::npos)
      << text;
}

}  // namespace
}  // namespace snake3::app
