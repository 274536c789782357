/* old-kernel: runs a program as if on Linux 2.6.32, as far as system calls go. A seccomp filter
 * lets through only the ARM EABI calls that 2.6.32 has
 * (toolchain/syscalls/linux-2.6.32-arm-eabi.txt, compiled in as old_kernel_calls.h by
 * toolchain/system-test.sh) and makes every other one fail with ENOSYS, as the old kernel would;
 * then it executes the program, which inherits the filter. A fallback taken on ENOSYS (a C
 * library's statx -> fstatat64, clock_gettime64 -> clock_gettime,
 * ...) is thereby exercised for real on an ARM kernel.
 *   old-kernel [-v] PROGRAM ARGS...      -v: print how many calls are let through
 * Exit 127 when the filter or the exec fails. Built static for ARM by the system test. */
#include <errno.h>
#include <linux/audit.h>
#include <linux/filter.h>
#include <linux/seccomp.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include <sys/prctl.h>
#include <unistd.h>

#include "old_kernel_calls.h" /* static const unsigned old_kernel_calls[] = {...}; */

#define N_CALLS (sizeof old_kernel_calls / sizeof old_kernel_calls[0])

int main(int argc, char** argv) {
  int arg = 1;
  int verbose = 0;
  if (arg < argc && strcmp(argv[arg], "-v") == 0) {
    verbose = 1;
    ++arg;
  }
  if (arg >= argc) {
    fprintf(stderr, "usage: old-kernel [-v] PROGRAM ARGS...\n");
    return 127;
  }
  /* arch check, load nr, then per allowed call a compare and its ALLOW (BPF jumps are 8 bits:
   * pairs keep each one short), then ENOSYS for everything else. */
  static struct sock_filter prog[4 + 2 * N_CALLS + 1];
  size_t n = 0;
  prog[n++] =
      (struct sock_filter)BPF_STMT(BPF_LD | BPF_W | BPF_ABS, offsetof(struct seccomp_data, arch));
  prog[n++] = (struct sock_filter)BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, AUDIT_ARCH_ARM, 1, 0);
  prog[n++] = (struct sock_filter)BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_KILL_PROCESS);
  prog[n++] =
      (struct sock_filter)BPF_STMT(BPF_LD | BPF_W | BPF_ABS, offsetof(struct seccomp_data, nr));
  for (size_t i = 0; i < N_CALLS; ++i) {
    prog[n++] = (struct sock_filter)BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, old_kernel_calls[i], 0, 1);
    prog[n++] = (struct sock_filter)BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW);
  }
  prog[n++] = (struct sock_filter)BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ERRNO | (ENOSYS & 0xffff));
  struct sock_fprog fprog = {(unsigned short)n, prog};
  if (prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0 ||
      prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, &fprog) != 0) {
    fprintf(stderr, "old-kernel: seccomp: %s\n", strerror(errno));
    return 127;
  }
  if (verbose)
    fprintf(stderr, "old-kernel: %zu system calls of Linux 2.6.32, the rest ENOSYS\n", N_CALLS);
  execv(argv[arg], argv + arg);
  fprintf(stderr, "old-kernel: %s: %s\n", argv[arg], strerror(errno));
  return 127;
}
