#include "console/console_server.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <httplib.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <string_view>
#include <thread>
#include <vector>

#include "console/web_assets.hpp"

namespace snake3::app {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// Threads of the server: small stacks (mlockall(MCL_FUTURE) of the loop locks every new thread's
// whole stack in RAM; the Mini2440 has 64 MB) and normal priority whatever the creator's.
constexpr std::size_t kPlannerStackBytes = 512 * 1024;  // the planner (Eigen) runs there
constexpr std::size_t kStackBytes = 256 * 1024;
constexpr int kControlWorkers = 2;  // stop, relax, start
constexpr int kPlannerWorkers = 2;  // gait changes
constexpr int kGeneralWorkers = 3;  // the page, its assets, the state, refusals
constexpr std::size_t kMaxHeaderBytes = 8192;
constexpr std::size_t kStreamBacklogBytes = 256 * 1024;  // a stream not read: dropped beyond
constexpr auto kWorkerIo = 5s;                           // a worker's read or write
constexpr auto kStateEvery = 250ms;                      // the stream's state events
constexpr auto kStopGrace = 300ms;  // stop(): requests in progress may finish within this

bool spawn(pthread_t& th, std::size_t stack, void* (*fn)(void*), void* arg) {
  pthread_attr_t attr;
  if (pthread_attr_init(&attr) != 0) return false;
  (void)pthread_attr_setstacksize(&attr, stack);
  (void)pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
  (void)pthread_attr_setschedpolicy(&attr, SCHED_OTHER);
  sched_param sp{};
  sp.sched_priority = 0;
  (void)pthread_attr_setschedparam(&attr, &sp);
  const int rc = pthread_create(&th, &attr, fn, arg);
  pthread_attr_destroy(&attr);
  return rc == 0;
}

int millis_until(Clock::time_point t) {
  const auto d = std::chrono::duration_cast<std::chrono::milliseconds>(t - Clock::now()).count();
  return static_cast<int>(std::clamp<long long>(d, 0, 60000));
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string sockaddr_ip(const sockaddr_in& a) {
  char buf[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &a.sin_addr, buf, sizeof buf);
  return buf;
}

// The Host header names this console: the address the connection came to, or localhost (a
// page of another name that resolves here, DNS rebinding, is refused). Any port: a forwarded
// port keeps its own.
bool host_ok(std::string_view host, std::string_view local_ip) {
  if (host.empty()) return false;
  std::string_view name = host;
  if (name.front() == '[') {
    const auto close = name.find(']');
    if (close == std::string_view::npos) return false;
    name = name.substr(0, close + 1);
  } else if (const auto colon = name.rfind(':'); colon != std::string_view::npos) {
    name = name.substr(0, colon);
  }
  const std::string n = lower(name);
  return n == "localhost" || n == "127.0.0.1" || n == "[::1]" ||
         (!local_ip.empty() && n == local_ip);
}

// FNV-1a, 64 bits: the ETag of an asset.
std::string etag_of(const unsigned char* data, std::size_t size) {
  std::uint64_t h = 1469598103934665603ULL;
  for (std::size_t i = 0; i < size; ++i) {
    h ^= data[i];
    h *= 1099511628211ULL;
  }
  char buf[24];
  std::snprintf(buf, sizeof buf, "\"%016llx\"", static_cast<unsigned long long>(h));
  return buf;
}

constexpr const char* kCsp =
    "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data: blob:; "
    "connect-src 'self'; worker-src 'self'; frame-ancestors 'none'; base-uri 'none'; "
    "form-action 'none'";

httplib::Headers security_headers() {
  return {{"X-Content-Type-Options", "nosniff"},
          {"Content-Security-Policy", kCsp},
          {"X-Frame-Options", "DENY"},
          {"Referrer-Policy", "no-referrer"}};
}
std::string security_header_lines() {
  std::string s;
  for (const auto& [k, v] : security_headers()) s += k + ": " + v + "\r\n";
  return s;
}

struct Route {
  std::string_view path;
  std::string_view method;
  bool control;  // changes something: needs the token, logged with its peer
};
// The API: one row a route (a new endpoint is a row here and a handler in install()).
constexpr Route kApiRoutes[] = {
    {"/api/state", "GET", false},    {"/api/telemetry", "GET", false}, {"/api/gait", "POST", true},
    {"/api/stop", "POST", true},     {"/api/relax", "POST", true},     {"/api/start", "POST", true},
    {"/api/maneuver", "POST", true},
};
const Route* find_route(std::string_view path) {
  for (const Route& r : kApiRoutes) {
    if (r.path == path) return &r;
  }
  return nullptr;
}

void send_json(httplib::Response& res, int status, const std::string& body) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  res.set_content(body, "application/json");
}
void send_error(httplib::Response& res, int status, std::string message) {
  send_json(res, status, ApiError{status, std::move(message), std::nullopt}.json());
}

// A whole answer written by the I/O thread itself (a refusal before any worker), then closed.
std::string raw_answer(int status, const char* reason, const std::string& message) {
  const std::string body = ApiError{status, message, std::nullopt}.json();
  return "HTTP/1.1 " + std::to_string(status) + " " + reason +
         "\r\nContent-Type: application/json\r\nCache-Control: no-store\r\n" +
         security_header_lines() + "Content-Length: " + std::to_string(body.size()) +
         "\r\nConnection: close\r\n\r\n" + body;
}

// Best effort on a non-blocking socket (a short answer fits its buffer).
void write_some(int fd, const std::string& s) {
  (void)::send(fd, s.data(), s.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
}

// A request as far as the I/O thread needs to route it.
struct Head {
  std::string method, path, host;
  std::size_t header_bytes = 0;
  std::size_t content_length = 0;
  bool chunked = false;
};
// The header block of `buf` if it is whole.
std::optional<Head> parse_head(const std::string& buf) {
  const auto end = buf.find("\r\n\r\n");
  if (end == std::string::npos) return std::nullopt;
  Head h;
  h.header_bytes = end + 4;
  const auto line_end = buf.find("\r\n");
  const std::string_view line(buf.data(), line_end);
  const auto sp1 = line.find(' ');
  const auto sp2 = sp1 == std::string_view::npos ? sp1 : line.find(' ', sp1 + 1);
  if (sp1 != std::string_view::npos) h.method = std::string(line.substr(0, sp1));
  if (sp2 != std::string_view::npos) {
    std::string_view target = line.substr(sp1 + 1, sp2 - sp1 - 1);
    h.path = std::string(target.substr(0, target.find('?')));
  }
  std::size_t pos = line_end + 2;
  while (pos < end) {
    const auto eol = buf.find("\r\n", pos);
    const std::string_view hl(buf.data() + pos, eol - pos);
    pos = eol + 2;
    const auto colon = hl.find(':');
    if (colon == std::string_view::npos) continue;
    const std::string key = lower(hl.substr(0, colon));
    std::string_view v = hl.substr(colon + 1);
    while (!v.empty() && (v.front() == ' ' || v.front() == '\t')) v.remove_prefix(1);
    while (!v.empty() && (v.back() == ' ' || v.back() == '\t')) v.remove_suffix(1);
    if (key == "host") {
      h.host = std::string(v);
    } else if (key == "content-length") {
      h.content_length =
          static_cast<std::size_t>(std::strtoull(std::string(v).c_str(), nullptr, 10));
    } else if (key == "transfer-encoding") {
      h.chunked = lower(v).find("chunked") != std::string::npos;
    }
  }
  return h;
}

// cpp-httplib's request parser and router over a connection the I/O thread has read the start
// of: the bytes it read first, then the socket (with a timeout; never blocking for long).
class BufferedStream : public httplib::Stream {
 public:
  BufferedStream(int fd, std::string buf, std::string peer_ip, int peer_port)
      : fd_(fd), buf_(std::move(buf)), peer_ip_(std::move(peer_ip)), peer_port_(peer_port) {}
  bool is_readable() const override { return pos_ < buf_.size() || wait(POLLIN, 0); }
  bool is_writable() const override { return wait(POLLOUT, ms(kWorkerIo)); }
  ssize_t read(char* ptr, size_t size) override {
    if (pos_ < buf_.size()) {
      const std::size_t n = std::min(size, buf_.size() - pos_);
      std::memcpy(ptr, buf_.data() + pos_, n);
      pos_ += n;
      return static_cast<ssize_t>(n);
    }
    if (!wait(POLLIN, ms(kWorkerIo))) return -1;
    return ::recv(fd_, ptr, size, 0);
  }
  ssize_t write(const char* ptr, size_t size) override {
    std::size_t done = 0;
    while (done < size) {
      if (!wait(POLLOUT, ms(kWorkerIo))) return -1;
      const ssize_t n = ::send(fd_, ptr + done, size - done, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
      if (n <= 0) return -1;
      done += static_cast<std::size_t>(n);
    }
    return static_cast<ssize_t>(size);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = peer_ip_;
    port = peer_port_;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    sockaddr_in a{};
    socklen_t len = sizeof a;
    if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) == 0) {
      ip = sockaddr_ip(a);
      port = ntohs(a.sin_port);
    }
  }
  socket_t socket() const override { return fd_; }

 private:
  static int ms(std::chrono::milliseconds d) { return static_cast<int>(d.count()); }
  bool wait(short events, int timeout_ms) const {
    pollfd p{fd_, events, 0};
    for (;;) {
      const int rc = ::poll(&p, 1, timeout_ms);
      if (rc < 0 && errno == EINTR) continue;
      return rc > 0 && (p.revents & (events | POLLHUP | POLLERR)) != 0;
    }
  }
  int fd_;
  std::string buf_;
  std::size_t pos_ = 0;
  std::string peer_ip_;
  int peer_port_;
};

// process_request is protected: this is the whole of our use of it.
class Router : public httplib::Server {
 public:
  using httplib::Server::process_request;
};

struct Conn {
  int fd = -1;
  std::string buf;
  std::string peer;
  int peer_port = 0;
  Clock::time_point deadline;
  bool started = false;  // a byte of the current request has arrived
  // The request's bytes (header and body) in `buf`; what follows is the next request's. A
  // connection whose body was not read whole (chunked, over the limit) is not kept alive.
  std::size_t request_bytes = 0;
  bool reusable = false;
};

struct StreamConn {
  int fd = -1;
  std::string out;
  std::string peer;
  bool closing = false;  // close once `out` is written
};

class Pool {
 public:
  void push(Conn c) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      jobs_.push_back(std::move(c));
    }
    cond_.notify_one();
  }
  // The next job, or nothing once stopped.
  std::optional<Conn> take() {
    std::unique_lock<std::mutex> lock(mutex_);
    cond_.wait(lock, [&] { return !jobs_.empty() || stopped_; });
    if (stopped_) return std::nullopt;
    Conn c = std::move(jobs_.front());
    jobs_.pop_front();
    return c;
  }
  // Stops the workers; the jobs not begun are given back (to be closed).
  std::deque<Conn> stop() {
    std::deque<Conn> left;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stopped_ = true;
      left.swap(jobs_);
    }
    cond_.notify_all();
    return left;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cond_;
  std::deque<Conn> jobs_;
  bool stopped_ = false;
};

}  // namespace

struct ConsoleServer::Core {
  Core(ConsoleSetup s, ConsoleLink& l) : setup(std::move(s)), link(&l) {}
  ~Core() {
    for (const int fd : wake) {
      if (fd >= 0) ::close(fd);
    }
  }
  Core(const Core&) = delete;
  Core& operator=(const Core&) = delete;

  ConsoleSetup setup;
  // The loop's hand-offs, until stop(): a worker that outlives the server (a planning that
  // would not end) finds nullptr and gives up.
  std::mutex link_mutex;
  ConsoleLink* link;
  Router svr;
  std::vector<std::string> etags;  // one an asset
  Pool control_pool, planner_pool, general_pool;
  int listen_fd = -1;
  int wake[2] = {-1, -1};  // a pipe: workers hand connections back, stop() wakes the I/O thread
  pthread_t io_thread{};
  bool running = false;
  std::atomic<bool> stopping{false};
  std::atomic<int> streams{0};
  std::atomic<int> streams_ever{0};
  std::atomic<int> connections{0};
  std::mutex back_mutex;
  std::vector<Conn> back;  // keep-alive connections workers handed back
  std::mutex busy_mutex;
  std::set<int> busy;  // sockets a worker is answering on

  // --- the link ---
  ConsoleSnapshot latest() {
    const std::lock_guard<std::mutex> lock(link_mutex);
    if (link == nullptr) {
      ConsoleSnapshot s;
      s.final = true;
      s.state = RunState::kDone;
      return s;
    }
    return link->latest();
  }
  std::uint32_t push(const ConsoleCommand& c) {
    const std::lock_guard<std::mutex> lock(link_mutex);
    return link == nullptr ? 0 : link->push_command(c);
  }

  // Queues a command and waits (on this HTTP thread, never the loop) for the tick's answer.
  std::optional<CommandResult> submit(const ConsoleCommand& c, std::chrono::milliseconds wait) {
    const std::uint32_t seq = push(c);
    if (seq == 0) return std::nullopt;
    const auto deadline = Clock::now() + wait;
    while (Clock::now() < deadline && !stopping.load()) {
      const ConsoleSnapshot s = latest();
      const CommandAck& a = s.acks[seq % kConsoleQueueSlots];
      if (a.seq == seq) return a.result;
      std::this_thread::sleep_for(2ms);
    }
    return CommandResult::kNone;  // queued, not answered yet (the loop has not begun)
  }

  static void stamp(ConsoleCommand& c, const httplib::Request& req) {
    const std::size_t n = std::min(req.remote_addr.size(), c.from.size() - 1);
    std::memcpy(c.from.data(), req.remote_addr.data(), n);
    c.from[n] = '\0';
  }

  void control(const httplib::Request& req, httplib::Response& res, ConsoleCommand::Kind kind) {
    if (auto e = check_empty_request(req.body)) return send_json(res, e->status, e->json());
    const ConsoleSnapshot s = latest();
    if (s.final) return send_error(res, 409, "the run is over");
    if (kind == ConsoleCommand::Kind::kStart && !setup.wait_for_start) {
      return send_error(res, 409, "this run was not started with --wait-for-start");
    }
    ConsoleCommand c;
    c.kind = kind;
    stamp(c, req);
    const auto r = submit(c, 1000ms);
    if (!r) return send_error(res, 503, "the loop's command queue is full; try again");
    if (*r == CommandResult::kConflict) {
      return send_error(res, 409,
                        std::string("cannot start now (state: ") + to_string(s.state) + ")");
    }
    nlohmann::ordered_json j{{"ok", true}, {"applied", *r == CommandResult::kApplied}};
    send_json(res, 200, j.dump());
  }

  void gait_change(const httplib::Request& req, httplib::Response& res) {
    auto body = parse_gait_request(req.body);
    if (!body) return send_json(res, body.error().status, body.error().json());
    const GaitPlanner& plan = setup.planner ? setup.planner : GaitPlanner(plan_gait_change);
    // A change whose start the loop found passed (the check took longer than the lead) is
    // planned again from a fresh snapshot, a few times.
    for (int attempt = 0; attempt < 3; ++attempt) {
      auto cmd = plan(setup, *body, [this] { return latest(); });
      if (stopping.load()) return send_error(res, 503, "the console is shutting down");
      if (!cmd) return send_json(res, cmd.error().status, cmd.error().json());
      stamp(*cmd, req);
      const auto r = submit(*cmd, 2000ms);
      if (!r) return send_error(res, 503, "the loop's command queue is full; try again");
      if (*r == CommandResult::kTooLate) continue;
      if (*r != CommandResult::kApplied) {
        return send_error(res, 409, "the gait changed, stopped or is not running; try again");
      }
      const char* dir = cmd->to.wave_speed_mps < 0 ? "tail_first" : "head_first";
      nlohmann::ordered_json j{
          {"ok", true},           {"alpha", cmd->to.alpha_rad},
          {"kn", cmd->to.kn},     {"wave_speed", std::abs(cmd->to.wave_speed_mps)},
          {"direction", dir},     {"t0", cmd->t0_s},
          {"ramp_s", cmd->ramp_s}};
      return send_json(res, 200, j.dump());
    }
    send_error(res, 503, "the loop did not take the change in time; try again");
  }

  // POST /api/maneuver: planned in console_api (plan_maneuver), handed to the loop like a gait
  // change.
  void maneuver(const httplib::Request& req, httplib::Response& res) {
    auto body = parse_maneuver_request(req.body);
    if (!body) return send_json(res, body.error().status, body.error().json());
    for (int attempt = 0; attempt < 3; ++attempt) {
      auto cmd = plan_maneuver(setup, *body, [this] { return latest(); });
      if (!cmd) return send_json(res, cmd.error().status, cmd.error().json());
      const auto r = submit(*cmd, 2000ms);
      if (!r) return send_error(res, 503, "the loop's command queue is full; try again");
      if (*r == CommandResult::kTooLate) continue;
      if (*r != CommandResult::kApplied) {
        return send_error(res, 409,
                          "the gait, the lift or the crossing changed, a stop is under way or the "
                          "gait is not running");
      }
      if (cmd->kind == ConsoleCommand::Kind::kCross) {
        const bool gap = body->kind == ManeuverRequest::Kind::kCrossGap;
        nlohmann::ordered_json j{{"ok", true},
                                 {"kind", gap ? "cross_gap" : "climb_step"},
                                 {"t0", cmd->t0_s},
                                 {"end_s", cmd->schedule.end_s()},
                                 {"ramp_s", cmd->ramp_s},
                                 {"head_m", cmd->head_m},
                                 {"at_m", cmd->head_m + cmd->ahead_m}};
        return send_json(res, 200, j.dump());
      }
      const bool lift = cmd->kind == ConsoleCommand::Kind::kLiftHead;
      nlohmann::ordered_json j{{"ok", true},
                               {"kind", lift ? "lift_head" : "lower_head"},
                               {"t0", cmd->t0_s},
                               {"ramp_s", cmd->ramp_s}};
      if (lift) j["links"] = cmd->links;
      return send_json(res, 200, j.dump());
    }
    send_error(res, 503, "the loop did not take the maneuver in time; try again");
  }

  void install() {
    svr.set_payload_max_length(kMaxBodyBytes);
    svr.set_keep_alive_timeout(
        std::chrono::duration_cast<std::chrono::seconds>(kConsoleIdleTimeout).count());
    svr.set_keep_alive_max_count(1000);
    svr.set_default_headers(security_headers());
    svr.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      using HR = httplib::Server::HandlerResponse;
      if (!host_ok(req.get_header_value("Host"), req.local_addr)) {
        send_error(res, 403,
                   "Host '" + req.get_header_value("Host") + "' is not this console's address (" +
                       req.local_addr + " or localhost)");
        return HR::Handled;
      }
      const Route* route = find_route(req.path);
      if (route == nullptr) {
        if (find_web_asset(req.path) == nullptr) {
          send_error(res, 404, "no such path: " + req.path);
          return HR::Handled;
        }
        if (req.method != "GET") {
          res.set_header("Allow", "GET");
          send_error(res, 405, req.method + " is not allowed on " + req.path + " (GET)");
          return HR::Handled;
        }
        return HR::Unhandled;
      }
      if (req.method != route->method) {
        res.set_header("Allow", std::string(route->method));
        send_error(res, 405,
                   req.method + " is not allowed on " + req.path + " (" +
                       std::string(route->method) + ")");
        return HR::Handled;
      }
      if (route->control) {
        if (!token_ok(req.get_header_value("Authorization"), setup.token)) {
          res.set_header("WWW-Authenticate", "Bearer");
          send_error(res, 401,
                     req.has_header("Authorization")
                         ? "token rejected: this run's token is another (a new run makes a new "
                           "token)"
                         : "no token: a control request needs Authorization: Bearer <token>");
          return HR::Handled;
        }
        const std::string cl = req.get_header_value("Content-Length");
        const unsigned long long len = cl.empty() ? 0ULL : std::strtoull(cl.c_str(), nullptr, 10);
        if (len > kMaxBodyBytes) {
          send_error(res, 413,
                     "the body is " + std::to_string(len) + " bytes, more than " +
                         std::to_string(kMaxBodyBytes));
          return HR::Handled;
        }
      }
      return HR::Unhandled;
    });
    // Every control request in the run's log: who, what, the answer.
    svr.set_post_routing_handler([](const httplib::Request& req, const httplib::Response& res) {
      const Route* route = find_route(req.path);
      if (route == nullptr || !route->control || req.method != route->method) return;
      std::string what;
      if (res.status != 200) {
        const auto j = nlohmann::json::parse(res.body, nullptr, false);
        if (j.is_object() && j.contains("error") && j["error"].is_string()) {
          what = ": " + j["error"].get<std::string>();
        }
      } else if (req.path == "/api/gait" || req.path == "/api/maneuver") {
        what = " " + req.body;
      }
      spdlog::info("console: {} {} from {} -> {}{}", req.method, req.path, req.remote_addr,
                   res.status, what);
    });
    // httplib's own refusals (a chunked body over the limit, a malformed request): JSON too.
    svr.set_error_handler([](const httplib::Request&, httplib::Response& res) {
      if (res.body.empty()) {
        send_error(res, res.status, "request refused (HTTP " + std::to_string(res.status) + ")");
      }
    });
    etags.clear();
    for (std::size_t i = 0; i < web_asset_count(); ++i) {
      const WebAsset& a = web_asset(i);
      etags.push_back(etag_of(a.data, a.size));
    }
    for (std::size_t i = 0; i < web_asset_count(); ++i) {
      const WebAsset& a = web_asset(i);
      const std::string& tag = etags[i];
      svr.Get(std::string(a.path), [&a, &tag](const httplib::Request& req, httplib::Response& res) {
        // Revalidated on every load (the page changes with the firmware), sent only if changed.
        res.set_header("Cache-Control", "no-cache");
        res.set_header("ETag", tag);
        const std::string inm = req.get_header_value("If-None-Match");
        if (!inm.empty() && (inm == tag || inm == "*" || inm.find(tag) != std::string::npos)) {
          res.status = 304;
          return;
        }
        res.set_content(reinterpret_cast<const char*>(a.data), a.size, std::string(a.type));
      });
    }
    svr.Get("/api/state", [this](const httplib::Request&, httplib::Response& res) {
      send_json(res, 200, state_json(setup, latest()));
    });
    svr.Post("/api/gait", [this](const httplib::Request& req, httplib::Response& res) {
      gait_change(req, res);
    });
    svr.Post("/api/maneuver",
             [this](const httplib::Request& req, httplib::Response& res) { maneuver(req, res); });
    svr.Post("/api/stop", [this](const httplib::Request& req, httplib::Response& res) {
      control(req, res, ConsoleCommand::Kind::kStop);
    });
    svr.Post("/api/relax", [this](const httplib::Request& req, httplib::Response& res) {
      control(req, res, ConsoleCommand::Kind::kRelax);
    });
    svr.Post("/api/start", [this](const httplib::Request& req, httplib::Response& res) {
      control(req, res, ConsoleCommand::Kind::kStart);
    });
  }

  void close_conn(int fd) {
    ::close(fd);
    connections.fetch_sub(1);
  }

  // --- a worker: answers one request, hands a keep-alive connection back ---
  void answer(Conn c) {
    {
      const std::lock_guard<std::mutex> lock(busy_mutex);
      busy.insert(c.fd);
    }
    const int fd = c.fd;
    // An answer given without reading the body (a 401, a 404) leaves the body unread: the next
    // request starts after it, whatever the router read.
    std::string next = c.buf.size() > c.request_bytes ? c.buf.substr(c.request_bytes) : "";
    BufferedStream strm(fd, std::move(c.buf), c.peer, c.peer_port);
    bool closed = false;
    const bool ok = svr.process_request(strm, false, closed, nullptr);
    {
      const std::lock_guard<std::mutex> lock(busy_mutex);
      busy.erase(fd);
    }
    if (!ok || closed || !c.reusable || stopping.load()) return close_conn(fd);
    Conn again;
    again.fd = fd;
    again.buf = std::move(next);
    again.peer = std::move(c.peer);
    again.peer_port = c.peer_port;
    again.deadline = Clock::now() + kConsoleIdleTimeout;
    {
      const std::lock_guard<std::mutex> lock(back_mutex);
      back.push_back(std::move(again));
    }
    const char b = 1;
    (void)!::write(wake[1], &b, 1);
  }

  struct WorkerArg {
    std::shared_ptr<Core> core;
    Pool* pool;
  };
  static void* worker_main(void* p) {
    std::unique_ptr<WorkerArg> arg(static_cast<WorkerArg*>(p));
    while (auto c = arg->pool->take()) arg->core->answer(std::move(*c));
    return nullptr;
  }

  // --- the I/O thread ---
  void dispatch(Conn c, const Head& h) {
    c.request_bytes = h.header_bytes + h.content_length;
    c.reusable = !h.chunked && h.content_length <= kMaxBodyBytes;
    if (h.method == "GET" && h.path == "/api/telemetry") return open_stream(std::move(c), h);
    Pool* pool = &general_pool;
    if (h.method == "POST") {
      if (h.path == "/api/gait" || h.path == "/api/maneuver") {
        pool = &planner_pool;
      } else if (const Route* r = find_route(h.path); r != nullptr && r->control) {
        pool = &control_pool;
      }
    }
    pool->push(std::move(c));
  }

  std::vector<StreamConn> stream_conns;

  void open_stream(Conn c, const Head& h) {
    sockaddr_in a{};
    socklen_t len = sizeof a;
    const std::string local =
        ::getsockname(c.fd, reinterpret_cast<sockaddr*>(&a), &len) == 0 ? sockaddr_ip(a) : "";
    if (!host_ok(h.host, local)) {
      write_some(c.fd, raw_answer(403, "Forbidden",
                                  "Host '" + h.host + "' is not this console's address (" + local +
                                      " or localhost)"));
      return close_conn(c.fd);
    }
    if (streams.load() >= kMaxConsoleStreams) {
      write_some(c.fd, raw_answer(503, "Service Unavailable",
                                  "too many telemetry streams (at most " +
                                      std::to_string(kMaxConsoleStreams) + ")"));
      return close_conn(c.fd);
    }
    streams.fetch_add(1);
    streams_ever.fetch_add(1);
    StreamConn s;
    s.fd = c.fd;
    s.peer = c.peer;
    s.out = "HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\n" +
            security_header_lines() + "Connection: close\r\n\r\nretry: 500\n\n";
    // The state at once: a page knows the run (and its id) before the first sample.
    const ConsoleSnapshot snap = latest();
    s.out += "event: state\ndata: " + state_json(setup, snap) + "\n\n";
    if (snap.final) {
      s.out += "event: end\ndata: " + state_json(setup, snap) + "\n\n";
      s.closing = true;
    }
    stream_conns.push_back(std::move(s));
    flush(stream_conns.back());
  }

  // Writes what the socket takes; false when the stream is gone.
  static bool flush(StreamConn& s) {
    while (!s.out.empty()) {
      const ssize_t n = ::send(s.fd, s.out.data(), s.out.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return true;
      if (n <= 0) return false;
      s.out.erase(0, static_cast<std::size_t>(n));
    }
    return !s.closing;
  }

  void io_loop() {
    std::vector<Conn> pending;
    const auto period = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(1.0 / setup.stream_hz));
    auto next_sample = Clock::now();
    auto next_state = Clock::now();
    std::uint32_t last_tick = 0;
    bool ended = false;
    std::vector<pollfd> fds;
    while (!stopping.load()) {
      fds.clear();
      fds.push_back({wake[0], POLLIN, 0});
      const bool can_accept = connections.load() < kMaxConsoleConnections;
      fds.push_back({listen_fd, static_cast<short>(can_accept ? POLLIN : 0), 0});
      for (const Conn& c : pending) fds.push_back({c.fd, POLLIN, 0});
      for (const StreamConn& s : stream_conns) {
        fds.push_back({s.fd, static_cast<short>(POLLIN | (s.out.empty() ? 0 : POLLOUT)), 0});
      }
      auto wake_at = next_sample;
      for (const Conn& c : pending) wake_at = std::min(wake_at, c.deadline);
      const int rc = ::poll(fds.data(), fds.size(), millis_until(wake_at));
      if (rc < 0 && errno != EINTR) break;
      if (stopping.load()) break;
      const auto now = Clock::now();
      if (fds[0].revents & POLLIN) {
        char b[64];
        while (::read(wake[0], b, sizeof b) > 0) {
        }
      }
      // Streams: a client that closed (or sent anything) is dropped; backlog written.
      std::vector<StreamConn> keep_streams;
      for (std::size_t i = 0; i < stream_conns.size(); ++i) {
        StreamConn& s = stream_conns[i];
        const short ev = fds[2 + pending.size() + i].revents;
        bool alive = (ev & (POLLERR | POLLHUP | POLLNVAL)) == 0;
        if (alive && (ev & POLLIN)) {
          char b[256];
          const ssize_t n = ::recv(s.fd, b, sizeof b, MSG_DONTWAIT);
          alive = n > 0 || (n < 0 && (errno == EAGAIN || errno == EINTR));
        }
        if (alive && (ev & POLLOUT)) alive = flush(s);
        if (alive) {
          keep_streams.push_back(std::move(s));
        } else {
          close_conn(s.fd);
          streams.fetch_sub(1);
        }
      }
      stream_conns.swap(keep_streams);
      // Requests arriving: read what is there; whole ones go to their pool.
      std::vector<Conn> keep;
      std::map<std::string, int> per_peer;
      for (std::size_t i = 0; i < pending.size(); ++i) {
        Conn& c = pending[i];
        const short ev = fds[2 + i].revents;
        bool alive = (ev & (POLLERR | POLLNVAL)) == 0;
        if (alive && (ev & (POLLIN | POLLHUP))) {
          char b[4096];
          const ssize_t n = ::recv(c.fd, b, sizeof b, MSG_DONTWAIT);
          if (n > 0) {
            if (!c.started) {
              c.started = true;
              c.deadline = now + kConsoleRequestTimeout;
            }
            c.buf.append(b, static_cast<std::size_t>(n));
          } else if (n == 0 || (errno != EAGAIN && errno != EINTR)) {
            alive = false;
          }
        }
        if (!alive) {
          close_conn(c.fd);
          continue;
        }
        if (c.started || !c.buf.empty()) {
          if (auto h = parse_head(c.buf)) {
            const std::size_t want =
                h->header_bytes + (h->chunked ? 0 : std::min(h->content_length, kMaxBodyBytes));
            if (c.buf.size() >= want) {
              dispatch(std::move(c), *h);
              continue;
            }
          } else if (c.buf.size() > kMaxHeaderBytes) {
            write_some(c.fd, raw_answer(431, "Request Header Fields Too Large",
                                        "the request's header is over " +
                                            std::to_string(kMaxHeaderBytes) + " bytes"));
            close_conn(c.fd);
            continue;
          }
        }
        if (now >= c.deadline) {
          if (c.started) {
            write_some(c.fd,
                       raw_answer(408, "Request Timeout",
                                  "the request did not arrive within " +
                                      std::to_string(kConsoleRequestTimeout.count()) + " ms"));
          }
          close_conn(c.fd);
          continue;
        }
        ++per_peer[c.peer];
        keep.push_back(std::move(c));
      }
      pending.swap(keep);
      // Connections handed back by workers (keep-alive).
      {
        const std::lock_guard<std::mutex> lock(back_mutex);
        for (Conn& c : back) {
          ++per_peer[c.peer];
          c.started = !c.buf.empty();
          if (c.started) c.deadline = now + kConsoleRequestTimeout;
          pending.push_back(std::move(c));
        }
        back.clear();
      }
      // New connections, within the caps.
      if (fds[1].revents & POLLIN) {
        for (;;) {
          sockaddr_in a{};
          socklen_t len = sizeof a;
          // accept() and two fcntl()s, not accept4(): ARM kernels before 2.6.36 (the
          // Mini2440's 2.6.32) have no accept4 (toolchain/check-syscalls.sh).
          const int fd = ::accept(listen_fd, reinterpret_cast<sockaddr*>(&a), &len);
          if (fd < 0) break;
          (void)::fcntl(fd, F_SETFD, FD_CLOEXEC);
          (void)::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
          const int one = 1;
          (void)::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
          std::string peer = sockaddr_ip(a);
          if (connections.load() >= kMaxConsoleConnections ||
              per_peer[peer] >= kConsoleMaxPendingPerPeer) {
            ::close(fd);
            continue;
          }
          connections.fetch_add(1);
          ++per_peer[peer];
          Conn c;
          c.fd = fd;
          c.peer = std::move(peer);
          c.peer_port = ntohs(a.sin_port);
          c.deadline = now + kConsoleIdleTimeout;
          pending.push_back(std::move(c));
        }
      }
      // The streams' next sample: one JSON for every stream.
      if (now >= next_sample) {
        next_sample += period;
        if (next_sample < now) next_sample = now + period;  // behind: no burst to catch up
        if (!stream_conns.empty() && !ended) {
          const ConsoleSnapshot s = latest();
          std::string msg;
          if (s.tick != last_tick && s.tick != 0) {
            last_tick = s.tick;
            msg = "data: " + telemetry_json(setup, s) + "\n\n";
          }
          if (now >= next_state || s.final) {
            next_state = now + kStateEvery;
            msg += "event: state\ndata: " + state_json(setup, s) + "\n\n";
          }
          if (s.final) {
            msg += "event: end\ndata: " + state_json(setup, s) + "\n\n";
            ended = true;
          }
          for (StreamConn& sc : stream_conns) {
            sc.out += msg;
            sc.closing = sc.closing || ended;
            if (sc.out.size() > kStreamBacklogBytes) {
              sc.out.clear();  // not reading: dropped
              sc.closing = true;
            }
            if (!flush(sc)) sc.closing = true;
          }
          // Closed at once when written (or not reading: dropped).
          std::vector<StreamConn> left;
          for (StreamConn& sc : stream_conns) {
            if (sc.closing && sc.out.empty()) {
              close_conn(sc.fd);
              streams.fetch_sub(1);
            } else {
              left.push_back(std::move(sc));
            }
          }
          stream_conns.swap(left);
        }
      }
    }
    for (const Conn& c : pending) close_conn(c.fd);
    for (const StreamConn& s : stream_conns) {
      close_conn(s.fd);
      streams.fetch_sub(1);
    }
    stream_conns.clear();
  }
};

ConsoleServer::ConsoleServer(ConsoleSetup setup, ConsoleLink& link) {
  if (setup.run_id.empty()) setup.run_id = random_token().substr(0, 12);
  core_ = std::make_shared<Core>(std::move(setup), link);
  core_->install();
}

ConsoleServer::~ConsoleServer() {
  stop();
}

Result<int, std::string> ConsoleServer::start(const std::string& address, int port) {
  auto& c = *core_;
  if (c.running) return fail(std::string("the console is already serving"));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  const std::string where = address + ":" + std::to_string(port);
  if (::inet_pton(AF_INET, address.c_str(), &a.sin_addr) != 1) {
    return fail("cannot listen on " + where + ": not an IPv4 address");
  }
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) return fail("cannot listen on " + where + ": " + std::strerror(errno));
  const int one = 1;
  (void)::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(fd, 128) != 0) {
    const int e = errno;
    ::close(fd);
    return fail("cannot listen on " + where + ": " + std::strerror(e));
  }
  socklen_t len = sizeof a;
  (void)::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  if (::pipe2(c.wake, O_NONBLOCK | O_CLOEXEC) != 0) {
    ::close(fd);
    return fail(std::string("cannot make the console's wake-up pipe: ") + std::strerror(errno));
  }
  c.listen_fd = fd;
  const auto io_main = [](void* self) -> void* {
    static_cast<Core*>(self)->io_loop();
    return nullptr;
  };
  if (!spawn(c.io_thread, kStackBytes, io_main, &c)) {
    ::close(fd);
    return fail(std::string("cannot start the console's I/O thread"));
  }
  c.running = true;
  // Workers are detached: each holds the core, so stop() never waits for one.
  const auto workers = [&](Pool& pool, int n, std::size_t stack) {
    for (int i = 0; i < n; ++i) {
      pthread_t th{};
      auto* arg = new Core::WorkerArg{core_, &pool};
      if (spawn(th, stack, &Core::worker_main, arg)) {
        pthread_detach(th);
      } else {
        delete arg;
      }
    }
  };
  workers(c.control_pool, kControlWorkers, kStackBytes);
  workers(c.planner_pool, kPlannerWorkers, kPlannerStackBytes);
  workers(c.general_pool, kGeneralWorkers, kStackBytes);
  return static_cast<int>(ntohs(a.sin_port));
}

void ConsoleServer::linger(std::chrono::milliseconds max) {
  auto& c = *core_;
  if (!c.running || c.streams_ever.load() == 0) return;
  const auto deadline = Clock::now() + max;
  while (c.streams.load() > 0 && Clock::now() < deadline) std::this_thread::sleep_for(20ms);
  // A page may ask for the state once more when its stream ends.
  const auto grace = std::min(deadline, Clock::now() + 500ms);
  std::this_thread::sleep_until(grace);
}

void ConsoleServer::stop() {
  auto& c = *core_;
  if (!c.running) return;
  c.stopping = true;
  const char b = 1;
  (void)!::write(c.wake[1], &b, 1);
  pthread_join(c.io_thread, nullptr);  // never blocks: the I/O thread only polls
  ::close(c.listen_fd);
  c.listen_fd = -1;
  for (Pool* p : {&c.control_pool, &c.planner_pool, &c.general_pool}) {
    for (const Conn& left : p->stop()) c.close_conn(left.fd);
  }
  // A request in progress has a moment to be answered (the stop or relax that ended the run is
  // answered after the loop took it); then it gets an end of file, whatever its worker is doing
  // (the worker closes the socket when it returns).
  const auto grace = Clock::now() + kStopGrace;
  for (;;) {
    {
      const std::lock_guard<std::mutex> lock(c.busy_mutex);
      if (c.busy.empty() || Clock::now() >= grace) {
        for (const int fd : c.busy) ::shutdown(fd, SHUT_RDWR);
        break;
      }
    }
    std::this_thread::sleep_for(5ms);
  }
  {
    const std::lock_guard<std::mutex> lock(c.back_mutex);
    for (const Conn& k : c.back) c.close_conn(k.fd);
    c.back.clear();
  }
  {
    const std::lock_guard<std::mutex> lock(c.link_mutex);
    c.link = nullptr;
  }
  c.running = false;
}

int ConsoleServer::streams() const {
  return core_->streams.load();
}

const std::string& ConsoleServer::run_id() const {
  return core_->setup.run_id;
}

}  // namespace snake3::app
