#include "run/realtime.hpp"

#include <fmt/format.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace snake3::app {

RealtimeOutcome enter_realtime(int priority) {
  RealtimeOutcome o;
  sched_param sp{};
  sp.sched_priority = priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  o.fifo = rc == 0;
  const std::string fifo_text =
      o.fifo ? fmt::format("SCHED_FIFO priority {}", priority)
             : fmt::format("SCHED_FIFO refused ({}), normal priority", std::strerror(rc));
  o.locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  const std::string lock_text =
      o.locked ? std::string("memory locked")
               : fmt::format("mlockall refused ({}), memory not locked", std::strerror(errno));
  o.message = fmt::format("loop thread: {}; {}", fifo_text, lock_text);
  if (!o.fifo || !o.locked) o.message += " (run as root or with CAP_SYS_NICE/CAP_IPC_LOCK)";
  return o;
}

void leave_realtime(const RealtimeOutcome& o) {
  if (o.fifo) {
    sched_param sp{};
    sp.sched_priority = 0;
    (void)pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp);
  }
  if (o.locked) (void)munlockall();
}

}  // namespace snake3::app
