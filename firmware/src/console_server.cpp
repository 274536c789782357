#include "console_server.hpp"

#include <httplib.h>
#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string_view>
#include <thread>
#include <vector>

#include "web_assets.hpp"

namespace snake3::app {
namespace {

using namespace std::chrono_literals;

// Threads of the server: small stacks (mlockall(MCL_FUTURE) of the loop locks every new thread's
// whole stack in RAM; the Mini2440 has 64 MB) and normal priority whatever the creator's.
constexpr std::size_t kStackBytes = 512 * 1024;  // the planner (Eigen) runs on a worker
constexpr std::size_t kWorkers = 16;

bool spawn(pthread_t& th, void* (*fn)(void*), void* arg) {
  pthread_attr_t attr;
  if (pthread_attr_init(&attr) != 0) return false;
  (void)pthread_attr_setstacksize(&attr, kStackBytes);
  (void)pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
  (void)pthread_attr_setschedpolicy(&attr, SCHED_OTHER);
  sched_param sp{};
  sp.sched_priority = 0;
  (void)pthread_attr_setschedparam(&attr, &sp);
  const int rc = pthread_create(&th, &attr, fn, arg);
  pthread_attr_destroy(&attr);
  return rc == 0;
}

// httplib's task queue on our own threads (its ThreadPool uses std::thread's default stacks).
class SmallStackPool : public httplib::TaskQueue {
 public:
  explicit SmallStackPool(std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      pthread_t th{};
      if (spawn(th, &SmallStackPool::main, this)) threads_.push_back(th);
    }
  }
  ~SmallStackPool() override = default;
  void enqueue(std::function<void()> fn) override {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      jobs_.push_back(std::move(fn));
    }
    cond_.notify_one();
  }
  void shutdown() override {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      shutdown_ = true;
    }
    cond_.notify_all();
    for (pthread_t th : threads_) pthread_join(th, nullptr);
    threads_.clear();
  }

 private:
  static void* main(void* self) {
    auto& p = *static_cast<SmallStackPool*>(self);
    for (;;) {
      std::function<void()> fn;
      {
        std::unique_lock<std::mutex> lock(p.mutex_);
        p.cond_.wait(lock, [&] { return !p.jobs_.empty() || p.shutdown_; });
        if (p.shutdown_ && p.jobs_.empty()) return nullptr;
        fn = std::move(p.jobs_.front());
        p.jobs_.pop_front();
      }
      fn();
    }
  }
  std::vector<pthread_t> threads_;
  std::deque<std::function<void()>> jobs_;
  std::mutex mutex_;
  std::condition_variable cond_;
  bool shutdown_ = false;
};

struct Route {
  std::string_view path;
  std::string_view method;
  bool control;  // changes something: needs the token
};
constexpr Route kApiRoutes[] = {
    {"/api/state", "GET", false}, {"/api/telemetry", "GET", false}, {"/api/gait", "POST", true},
    {"/api/stop", "POST", true},  {"/api/relax", "POST", true},     {"/api/start", "POST", true},
};

void send_json(httplib::Response& res, int status, const std::string& body) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  res.set_content(body, "application/json");
}
void send_error(httplib::Response& res, int status, std::string message) {
  send_json(res, status, ApiError{status, std::move(message), std::nullopt}.json());
}

}  // namespace

struct ConsoleServer::Impl {
  Impl(ConsoleSetup s, ConsoleLink& l) : setup(std::move(s)), link(l) {}

  ConsoleSetup setup;
  ConsoleLink& link;
  httplib::Server svr;
  pthread_t thread{};
  bool running = false;
  std::atomic<int> streams{0};
  std::atomic<int> streams_ever{0};
  std::atomic<bool> stopping{false};

  ConsoleSnapshot latest() { return link.latest(); }

  // Queues a command and waits (on this HTTP thread, never the loop) for the tick's answer.
  std::optional<CommandResult> submit(const ConsoleCommand& c, std::chrono::milliseconds wait) {
    const std::uint32_t seq = link.push_command(c);
    if (seq == 0) return std::nullopt;
    const auto deadline = std::chrono::steady_clock::now() + wait;
    while (std::chrono::steady_clock::now() < deadline) {
      const ConsoleSnapshot s = latest();
      const CommandAck& a = s.acks[seq % kConsoleQueueSlots];
      if (a.seq == seq) return a.result;
      std::this_thread::sleep_for(2ms);
    }
    return CommandResult::kNone;  // queued, not answered yet (the loop has not begun)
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
    // A change whose start the loop found passed (the check took longer than the lead) is
    // planned again from a fresh snapshot, a few times.
    for (int attempt = 0; attempt < 3; ++attempt) {
      auto cmd = plan_gait_change(setup, *body, [this] { return latest(); });
      if (!cmd) return send_json(res, cmd.error().status, cmd.error().json());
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

  void telemetry(httplib::Response& res) {
    if (streams.fetch_add(1) >= kMaxConsoleStreams) {
      streams.fetch_sub(1);
      return send_error(
          res, 503,
          "too many telemetry streams (at most " + std::to_string(kMaxConsoleStreams) + ")");
    }
    streams_ever.fetch_add(1);
    struct Stream {
      std::chrono::steady_clock::time_point next;
      std::uint32_t last_tick = 0;
      bool ended = false;
    };
    auto st = std::make_shared<Stream>();
    st->next = std::chrono::steady_clock::now();
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / setup.stream_hz));
    res.set_header("Cache-Control", "no-store");
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, st, period](std::size_t, httplib::DataSink& sink) {
          if (st->ended || stopping.load()) {
            sink.done();
            return true;
          }
          std::this_thread::sleep_until(st->next);
          st->next += period;
          const auto now = std::chrono::steady_clock::now();
          if (st->next < now) st->next = now + period;  // fell behind: no burst to catch up
          const ConsoleSnapshot s = latest();
          if (s.tick != st->last_tick && s.tick != 0) {
            st->last_tick = s.tick;
            const std::string msg = "data: " + telemetry_json(setup, s) + "\n\n";
            if (!sink.write(msg.data(), msg.size())) return false;
          } else if (!sink.is_writable()) {
            return false;
          }
          if (s.final) {
            const std::string end = "event: end\ndata: " + state_json(setup, s) + "\n\n";
            if (!sink.write(end.data(), end.size())) return false;
            st->ended = true;
          }
          return true;
        },
        [this](bool) { streams.fetch_sub(1); });
  }

  void install() {
    svr.new_task_queue = [] { return new SmallStackPool(kWorkers); };
    svr.set_payload_max_length(kMaxBodyBytes);
    svr.set_keep_alive_timeout(2);
    svr.set_read_timeout(5);
    svr.set_write_timeout(5);
    svr.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      using HR = httplib::Server::HandlerResponse;
      const Route* route = nullptr;
      for (const Route& r : kApiRoutes) {
        if (r.path == req.path) route = &r;
      }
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
          send_error(res, 401, "a control request needs Authorization: Bearer <token>");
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
    // httplib's own refusals (a chunked body over the limit, a malformed request): JSON too.
    svr.set_error_handler([](const httplib::Request&, httplib::Response& res) {
      if (res.body.empty()) {
        send_error(res, res.status, "request refused (HTTP " + std::to_string(res.status) + ")");
      }
    });
    for (std::size_t i = 0; i < web_asset_count(); ++i) {
      const WebAsset& a = web_asset(i);
      svr.Get(std::string(a.path), [&a](const httplib::Request&, httplib::Response& res) {
        res.set_header("Cache-Control", "no-cache");
        res.set_content(reinterpret_cast<const char*>(a.data), a.size, std::string(a.type));
      });
    }
    svr.Get("/api/state", [this](const httplib::Request&, httplib::Response& res) {
      send_json(res, 200, state_json(setup, latest()));
    });
    svr.Get("/api/telemetry",
            [this](const httplib::Request&, httplib::Response& res) { telemetry(res); });
    svr.Post("/api/gait", [this](const httplib::Request& req, httplib::Response& res) {
      gait_change(req, res);
    });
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
};

ConsoleServer::ConsoleServer(ConsoleSetup setup, ConsoleLink& link)
    : impl_(std::make_unique<Impl>(std::move(setup), link)) {
  impl_->install();
}

ConsoleServer::~ConsoleServer() {
  stop();
}

Result<int, std::string> ConsoleServer::start(const std::string& address, int port) {
  auto& im = *impl_;
  int bound = port;
  if (port == 0) {
    bound = im.svr.bind_to_any_port(address);
    if (bound <= 0) return fail("cannot listen on " + address + ":0: " + std::strerror(errno));
  } else if (!im.svr.bind_to_port(address, port)) {
    return fail("cannot listen on " + address + ":" + std::to_string(port) + ": " +
                std::strerror(errno));
  }
  const auto main = [](void* self) -> void* {
    static_cast<Impl*>(self)->svr.listen_after_bind();
    return nullptr;
  };
  if (!spawn(im.thread, main, &im)) {
    im.svr.stop();
    return fail(std::string("cannot start the server's thread"));
  }
  im.running = true;
  return bound;
}

void ConsoleServer::linger(std::chrono::milliseconds max) {
  auto& im = *impl_;
  if (!im.running || im.streams_ever.load() == 0) return;
  const auto deadline = std::chrono::steady_clock::now() + max;
  while (im.streams.load() > 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);
  }
  // The page asks for the state once more when its stream ends.
  const auto grace = std::min(deadline, std::chrono::steady_clock::now() + 500ms);
  std::this_thread::sleep_until(grace);
}

void ConsoleServer::stop() {
  auto& im = *impl_;
  if (!im.running) return;
  im.stopping = true;
  im.svr.stop();
  pthread_join(im.thread, nullptr);
  im.running = false;
}

int ConsoleServer::streams() const {
  return impl_->streams.load();
}

}  // namespace snake3::app
