#pragma once
// Exit codes of build/bin/snake3: a contract scripts rely on. Keep them exactly.
namespace snake3::app {

enum ExitCode : int {
  kExitOk = 0,        // finished (also after a stop signal: SIGINT, SIGTERM, SIGHUP, ...)
  kExitInternal = 1,  // a bug: an invariant broke (never expected)
  kExitUsage = 2,     // usage or configuration error
  kExitFault = 3,     // stopped on a servo or bus fault
  kExitRefused = 4,   // gait refused by the limits
  kExitStartup = 5,   // start-up failure (port, missing servo, wrong model)
};

}  // namespace snake3::app
