//! `memcpy` and its AEABI forms for the board, in Thumb-2 assembly: words aligned on both
//! sides move 32 bytes per `LDM`/`STM` pair, the rest a word or a byte at a time.
//!
//! Why: the controller moves its small structs by value (a derivative's lanes, a model's
//! equations), and compiler-builtins' portable `memcpy` was a tenth of a step's
//! instructions on the Cortex-M4F. `tests/board_arithmetic.rs` checks copies of every
//! alignment and many lengths on the board against the desktop's.

core::arch::global_asm!(
    r#"
    .syntax unified
    .thumb

    .section .text.memcpy,"ax",%progbits
    .global memcpy
    .global __aeabi_memcpy
    .type memcpy,%function
    .type __aeabi_memcpy,%function
    .thumb_func
memcpy:
    .thumb_func
__aeabi_memcpy:
    @ r0 = destination, r1 = source, r2 = length; memcpy returns the destination.
    orr     r3, r0, r1
    tst     r3, #3
    beq     __aeabi_memcpy4
    @ Not both aligned: all of it a byte at a time, by the aligned copy's tail.
    mov     r12, r0
    b       .Lcopy_bytes
    .size memcpy, . - memcpy
    .size __aeabi_memcpy, . - __aeabi_memcpy

    .global __aeabi_memcpy4
    .global __aeabi_memcpy8
    .type __aeabi_memcpy4,%function
    .type __aeabi_memcpy8,%function
    .thumb_func
__aeabi_memcpy4:
    .thumb_func
__aeabi_memcpy8:
    @ Both word-aligned. r0 is kept (memcpy's result); r12 walks the destination.
    mov     r12, r0
    subs    r2, r2, #32
    blo     2f
    push    {{r4-r9, lr}}
1:
    ldmia   r1!, {{r3-r9, lr}}
    stmia   r12!, {{r3-r9, lr}}
    subs    r2, r2, #32
    bhs     1b
    pop     {{r4-r9, lr}}
2:
    adds    r2, r2, #28
    blo     4f
3:
    ldr     r3, [r1], #4
    str     r3, [r12], #4
    subs    r2, r2, #4
    bhs     3b
4:
    adds    r2, r2, #4
.Lcopy_bytes:
    cbz     r2, 6f
5:
    ldrb    r3, [r1], #1
    strb    r3, [r12], #1
    subs    r2, r2, #1
    bne     5b
6:
    bx      lr
    .size __aeabi_memcpy4, . - __aeabi_memcpy4
    .size __aeabi_memcpy8, . - __aeabi_memcpy8
"#
);
