@ Counting wrappers of the soft-float helpers and libm calls (ld --wrap=SYM for each symbol of
@ softfloat_symbols.def): __wrap_SYM adds one to snake3_sf_count_SYM and branches on to the real
@ SYM. Written in assembly because the RTABI compare helpers (__aeabi_cdcmple and the like)
@ return in the flags and must keep r0-r3: the wrapper touches only r0/r1 (saved), ip and the
@ flags before the real call, and leaves lr as the caller set it. ARMv4T, ARM state, position
@ independent (a PIE has no text relocations): the counter is reached PC-relative.
        .syntax unified
        .arm
        .text

        .macro SNAKE3_SF_WRAP name
        .globl  __wrap_\name
        .type   __wrap_\name, %function
        .p2align 2
__wrap_\name:
        stmfd   sp!, {r0, r1}
        ldr     r0, 2f
1:      add     r0, pc, r0              @ pc reads as 1b + 8
        ldr     r1, [r0]
        add     r1, r1, #1
        str     r1, [r0]
        ldmfd   sp!, {r0, r1}
        b       __real_\name
        .p2align 2
2:      .word   snake3_sf_count_\name - (1b + 8)
        .size   __wrap_\name, . - __wrap_\name

        .pushsection .bss
        .globl  snake3_sf_count_\name
        .type   snake3_sf_count_\name, %object
        .p2align 2
snake3_sf_count_\name:
        .space  4
        .size   snake3_sf_count_\name, 4
        .popsection
        .endm

#define X(name) SNAKE3_SF_WRAP name
#include "softfloat_symbols.def"
#undef X

        .section .note.GNU-stack, "", %progbits
