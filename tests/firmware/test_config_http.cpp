// The console's configuration keys (http.listen, http.token, http.stream_hz): off by default,
// [ADDR:]PORT with 127.0.0.1 as the default address, and errors that name the key and the line.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "config_errors.hpp"
#include "snake3/config/config.hpp"

namespace {

using snake3::config::parse_http_listen;
using namespace snake3::config::testing;  // config_errors.hpp

constexpr const char* kBase =
    "robot:\n"              // 1
    "  links: 4\n"          // 2
    "  link_length: 0.1\n"  // 3
    "  link_mass: 0.2\n"    // 4
    "gait:\n"               // 5
    "  alpha: 0.5\n"        // 6
    "  kn: 2.0\n";          // 7

TEST(ConfigHttp, OffByDefaultWithTheDefaultRate) {
  const auto r = parse_config(kBase, "test.yaml");
  ASSERT_TRUE(r.has_value()) << r.error().describe();
  EXPECT_FALSE(r->http.listen.has_value());
  EXPECT_TRUE(r->http.token.empty());
  EXPECT_DOUBLE_EQ(r->http.stream_hz, 25.0);
  // The default rate is never faster than the loop.
  const std::vector<std::string> slow{"loop.rate_hz=10"};
  const auto lowrate = parse_config(kBase, "test.yaml", slow);
  ASSERT_TRUE(lowrate.has_value()) << lowrate.error().describe();
  EXPECT_DOUBLE_EQ(lowrate->http.stream_hz, 10.0);
  // Off by default is not a "defaulted section" to warn about.
  for (const auto& s : r->defaulted_sections) EXPECT_NE(s, "http");
}

TEST(ConfigHttp, ListenTakesAPortOrAnAddressAndAPort) {
  const std::string text = std::string(kBase) +
                           "http:\n"
                           "  listen: 8080\n"
                           "  token: abcdefghijklmnop0123\n"
                           "  stream_hz: 10\n";
  const auto r = parse_config(text, "test.yaml");
  ASSERT_TRUE(r.has_value()) << r.error().describe();
  ASSERT_TRUE(r->http.listen.has_value());
  EXPECT_EQ(r->http.listen->address, "127.0.0.1");
  EXPECT_EQ(r->http.listen->port, 8080);
  EXPECT_EQ(r->http.token, "abcdefghijklmnop0123");
  EXPECT_DOUBLE_EQ(r->http.stream_hz, 10.0);

  const std::vector<std::string> sets{"http.listen=0.0.0.0:0"};
  const auto o = parse_config(kBase, "test.yaml", sets);
  ASSERT_TRUE(o.has_value()) << o.error().describe();
  ASSERT_TRUE(o->http.listen.has_value());
  EXPECT_EQ(o->http.listen->address, "0.0.0.0");
  EXPECT_EQ(o->http.listen->port, 0);

  const std::string off = std::string(kBase) + "http:\n  listen: null\n";
  const auto n = parse_config(off, "test.yaml");
  ASSERT_TRUE(n.has_value()) << n.error().describe();
  EXPECT_FALSE(n->http.listen.has_value());
}

TEST(ConfigHttp, ParseListenRefusesWhatIsNotAnAddressAndPort) {
  for (const char* bad :
       {"", "80a", "65536", "-1", "host:80", "1.2.3:80", ":80", "1.2.3.4:", "1.2.3.4:99999"}) {
    EXPECT_FALSE(parse_http_listen(bad).has_value()) << bad;
  }
  const auto ok = parse_http_listen("192.168.1.7:65535");
  ASSERT_TRUE(ok.has_value());
  EXPECT_EQ(ok->address, "192.168.1.7");
  EXPECT_EQ(ok->port, 65535);
}

TEST(ConfigHttp, ErrorsNameTheKeyAndTheLine) {
  struct Case {
    const char* section;
    const char* key;
    Kind kind;
    const char* says;
  };
  const Case cases[] = {
      {"http:\n  listen: 70000\n", "http.listen", Kind::kBadValue, "0..65535"},
      {"http:\n  listen: localhost:80\n", "http.listen", Kind::kBadValue, "IPv4"},
      {"http:\n  listen: [1, 2]\n", "http.listen", Kind::kWrongType, "[ADDR:]PORT"},
      {"http:\n  token: short\n", "http.token", Kind::kBadValue, "16..128"},
      {"http:\n  token: \"has a space in it, long enough\"\n", "http.token", Kind::kBadValue,
       "without spaces"},
      {"http:\n  stream_hz: 0\n", "http.stream_hz", Kind::kBadValue, "(0, 100]"},
      {"http:\n  stream_hz: nan\n", "http.stream_hz", Kind::kBadValue, "finite"},
      {"http:\n  stream_hz: fast\n", "http.stream_hz", Kind::kWrongType, "number"},
      {"http:\n  stream_hz: 60\nloop:\n  rate_hz: 50\n", "http.stream_hz", Kind::kBadValue,
       "loop.rate_hz"},
      {"http:\n  listn: 80\n", "http.listn", Kind::kUnknownKey, "did you mean 'http.listen'"},
  };
  for (const Case& c : cases) {
    const ConfigError e = expect_error(std::string(kBase) + c.section);
    EXPECT_EQ(e.key, c.key) << c.section;
    EXPECT_EQ(e.kind, c.kind) << c.section;
    EXPECT_EQ(e.line, 9) << c.section;  // line 8 is http:, the key below it
    EXPECT_NE(e.describe().find(c.says), std::string::npos) << e.describe();
    EXPECT_NE(e.describe().find(c.key), std::string::npos) << e.describe();
  }
  // From --set the error names the override.
  const ConfigError o = expect_error(kBase, {"http.stream_hz=500"});
  EXPECT_EQ(o.key, "http.stream_hz");
  EXPECT_NE(o.describe().find("--set http.stream_hz=500"), std::string::npos) << o.describe();
}

}  // namespace
