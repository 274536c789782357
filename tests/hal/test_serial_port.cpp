// The SerialPort contract, checked once in the base class for every backend: a closed port is
// kNotOpen, an empty buffer is 0 bytes, a rate of 0 is kBadBaud, and a port whose backend
// found the device gone is kDisconnected until close(), all without reaching the backend.
#include <gtest/gtest.h>

#include <array>
#include <string>

#include "snake3/hal/serial_port.hpp"

namespace snake3::hal {
namespace {

// A backend that counts the hooks called and can be told the device went away.
class CountingPort final : public SerialPort {
 public:
  int opens = 0, closes = 0, bauds = 0, writes = 0, reads = 0, flushes = 0, drains = 0;
  bool vanish_on_read = false;

  [[nodiscard]] bool is_open() const override { return open_; }
  [[nodiscard]] std::uint32_t baud() const override { return baud_; }
  [[nodiscard]] int calls() const {
    return opens + closes + bauds + writes + reads + flushes + drains;
  }

 protected:
  SerialStatus open_impl(std::string_view path, std::uint32_t baud) override {
    ++opens;
    open_ = true;
    baud_ = baud;
    set_info(PortInfo{PortKind::kNativeUart, Nanos{5}, std::string(path)});
    return {};
  }
  void close_impl() override {
    ++closes;
    open_ = false;
  }
  SerialStatus set_baud_impl(std::uint32_t baud) override {
    ++bauds;
    baud_ = baud;
    return {};
  }
  SerialCount write_impl(std::span<const std::uint8_t> bytes) override {
    ++writes;
    return bytes.size();
  }
  SerialCount read_impl(std::span<std::uint8_t> /*buf*/, Nanos /*deadline*/) override {
    ++reads;
    if (vanish_on_read) {
      mark_disconnected();
      return fail(SerialError::kDisconnected);
    }
    return std::size_t{1};
  }
  SerialStatus flush_input_impl() override {
    ++flushes;
    return {};
  }
  SerialStatus drain_output_impl() override {
    ++drains;
    return {};
  }

 private:
  bool open_ = false;
  std::uint32_t baud_ = 0;
};

TEST(SerialPortContract, EveryCallOnAClosedPortIsNotOpenWithoutReachingTheBackend) {
  CountingPort port;
  std::array<std::uint8_t, 4> buf{};
  EXPECT_EQ(port.write(buf).error(), SerialError::kNotOpen);
  EXPECT_EQ(port.read(buf, Nanos{0}).error(), SerialError::kNotOpen);
  EXPECT_EQ(port.set_baud(57'600).error(), SerialError::kNotOpen);
  EXPECT_EQ(port.flush_input().error(), SerialError::kNotOpen);
  EXPECT_EQ(port.drain_output().error(), SerialError::kNotOpen);
  port.close();
  EXPECT_EQ(port.calls(), 0);
  EXPECT_EQ(port.info().kind, PortKind::kSimulated);
}

TEST(SerialPortContract, ARateOfZeroAndEmptyBuffersNeverReachTheBackend) {
  CountingPort port;
  EXPECT_EQ(port.open("x", 0).error(), SerialError::kBadBaud);
  EXPECT_EQ(port.calls(), 0);
  ASSERT_TRUE(port.open("x", 1'000'000));
  EXPECT_EQ(port.set_baud(0).error(), SerialError::kBadBaud);
  EXPECT_EQ(port.baud(), 1'000'000U);
  const auto w = port.write({});
  ASSERT_TRUE(w);
  EXPECT_EQ(*w, 0U);
  const auto r = port.read({}, Nanos{0});
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, 0U);
  EXPECT_EQ(port.writes + port.reads + port.bauds, 0);
}

TEST(SerialPortContract, OpenClosesFirstAndReportsWhatTheBackendFound) {
  CountingPort port;
  ASSERT_TRUE(port.open("/dev/a", 1'000'000));
  EXPECT_EQ(port.info().kind, PortKind::kNativeUart);
  EXPECT_EQ(port.info().note, "/dev/a");
  ASSERT_TRUE(port.open("/dev/b", 57'600));
  EXPECT_EQ(port.closes, 1);
  EXPECT_EQ(port.opens, 2);
  EXPECT_EQ(port.info().note, "/dev/b");
  EXPECT_EQ(port.baud(), 57'600U);
}

TEST(SerialPortContract, ADisconnectedPortFailsEveryCallUntilClosedThenOpensAgain) {
  CountingPort port;
  ASSERT_TRUE(port.open("x", 1'000'000));
  port.vanish_on_read = true;
  std::array<std::uint8_t, 4> buf{};
  EXPECT_EQ(port.read(buf, Nanos{0}).error(), SerialError::kDisconnected);
  const int before = port.calls();
  EXPECT_EQ(port.read(buf, Nanos{0}).error(), SerialError::kDisconnected);
  EXPECT_EQ(port.write(buf).error(), SerialError::kDisconnected);
  EXPECT_EQ(port.set_baud(57'600).error(), SerialError::kDisconnected);
  EXPECT_EQ(port.flush_input().error(), SerialError::kDisconnected);
  EXPECT_EQ(port.drain_output().error(), SerialError::kDisconnected);
  EXPECT_EQ(port.calls(), before) << "a disconnected port must not reach the backend";
  port.close();
  EXPECT_FALSE(port.is_open());
  port.vanish_on_read = false;
  ASSERT_TRUE(port.open("x", 1'000'000));
  const auto r = port.read(buf, Nanos{0});
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, 1U);
}

TEST(SerialPortContract, EveryErrorHasAName) {
  for (auto e :
       {SerialError::kNotOpen, SerialError::kOpenFailed, SerialError::kBadBaud, SerialError::kIo,
        SerialError::kDisconnected, SerialError::kNotATerminal, SerialError::kBusy}) {
    EXPECT_NE(to_string(e), "unknown serial error");
  }
  EXPECT_EQ(to_string(SerialError::kBusy), "port busy");
  EXPECT_EQ(to_string(SerialError::kNotATerminal), "not a terminal");
}

}  // namespace
}  // namespace snake3::hal
