//! f64 addition, subtraction and multiplication for a Cortex-M4F, whose FPU has single
//! precision only: the `__aeabi_dadd`, `__aeabi_dsub` and `__aeabi_dmul` every f64 `+`,
//! `-` and `*` calls, in Thumb-2 assembly.
//!
//! Why: a profile of the board's plant step and decision shows compiler-builtins' portable
//! `__adddf3` and `__muldf3` as over half of the instructions. These do the common case
//! (normal operands, a normal result) in about a third of theirs, with `UMULL`/`UMAAL` and
//! the carry flag. Every other case (a zero, a subnormal, an infinity or a NaN among the
//! operands; a result that overflows or is subnormal) goes to compiler-builtins' own
//! `__adddf3` / `__muldf3`, untouched, so those keep exactly the bits they had.
//!
//! Both are correctly rounded to nearest, ties to even, as IEEE 754 asks, so the results
//! are the desktop's bit for bit. `tests/board_arithmetic.rs` checks that on the board
//! against the desktop's hardware, over random and edge-case operands (`src/cases.rs`).
//!
//! On the Cortex-M7 (`mps2-an500`) the FPU does f64 itself and these go unused.

core::arch::global_asm!(
    r#"
    .syntax unified
    .thumb

    @ Saves r4-r9 and lr; r4, r5 = the biased exponents of a (r1:r0) and b (r3:r2);
    @ r12 = 2046. Branches to `special` unless both are normal (exponent 1..=2046).
    .macro  both_normal_or special
    push    {{r4-r9, lr}}
    ubfx    r4, r1, #20, #11
    ubfx    r5, r3, #20, #11
    movw    r12, #2046
    sub     r6, r4, #1
    cmp     r6, r12
    bhs     \special
    sub     r6, r5, #1
    cmp     r6, r12
    bhs     \special
    .endm

    .section .text.__aeabi_dsub,"ax",%progbits
    .global __aeabi_dsub
    .type __aeabi_dsub,%function
    .thumb_func
__aeabi_dsub:
    @ a - b is a + (-b), as compiler-builtins' own subtraction is.
    eor     r3, r3, #0x80000000
    b       __aeabi_dadd
    .size __aeabi_dsub, . - __aeabi_dsub

    .section .text.__aeabi_dadd,"ax",%progbits
    .global __aeabi_dadd
    .type __aeabi_dadd,%function
    .thumb_func
__aeabi_dadd:
    @ a = r1:r0, b = r3:r2 (high:low words); the result in r1:r0.
    both_normal_or .Ladd_special
    @ Both normal. Order them so that |a| >= |b| (a NaN cannot reach here, so the
    @ slow path may see them swapped: it is commutative on everything else).
    bic     r6, r1, #0x80000000
    bic     r7, r3, #0x80000000
    cmp     r0, r2
    sbcs    r8, r6, r7
    bhs     1f
    mov     r8, r0
    mov     r0, r2
    mov     r2, r8
    mov     r8, r1
    mov     r1, r3
    mov     r3, r8
    mov     r8, r4
    mov     r4, r5
    mov     r5, r8
1:
    @ r4 = the result's exponent so far, r5 = the shift that aligns b.
    sub     r5, r4, r5
    @ The significands with their implicit bit, shifted left by 10: the leading bit at
    @ 62, ten bits to round with below, and room for a carry above.
    ubfx    r6, r1, #0, #20
    orr     r6, r6, #0x100000
    lsl     r6, r6, #10
    orr     r6, r6, r0, lsr #22
    lsl     r7, r0, #10
    ubfx    r8, r3, #0, #20
    orr     r8, r8, #0x100000
    lsl     r8, r8, #10
    orr     r8, r8, r2, lsr #22
    lsl     r9, r2, #10
    @ Shift b right by r5 (at most 63), or-ing what falls off into bit 0 (sticky).
    cmp     r5, #63
    it      hi
    movhi   r5, #63
    cmp     r5, #32
    bhs     2f
    rsb     r12, r5, #32
    lsl     lr, r9, r12
    lsr     r9, r9, r5
    lsl     r12, r8, r12
    orr     r9, r9, r12
    lsr     r8, r8, r5
    b       3f
2:
    sub     r12, r5, #32
    rsb     lr, r5, #64
    lsl     lr, r8, lr
    orr     lr, lr, r9
    lsr     r9, r8, r12
    mov     r8, #0
3:
    cmp     lr, #0
    it      ne
    orrne   r9, r9, #1
    @ Same signs: add; else subtract.
    eors    r12, r1, r3
    bmi     .Ladd_sub
    adds    r7, r7, r9
    adc     r6, r6, r8
    cmp     r6, #0
    bpl     .Ladd_round
    @ A carry into bit 63: one right, keeping what falls off.
    lsrs    r6, r6, #1
    rrxs    r7, r7
    it      cs
    orrcs   r7, r7, #1
    add     r4, r4, #1
    b       .Ladd_round
.Ladd_sub:
    subs    r7, r7, r9
    sbcs    r6, r6, r8
    orrs    r12, r6, r7
    beq     .Ladd_zero
    @ Normalise: the leading bit back to 62. Only when the exponents differ by at most
    @ one can it move by more than one place, and then nothing fell off.
    cmp     r6, #0
    bne     4f
    mov     r6, r7
    mov     r7, #0
    sub     r4, r4, #32
    cmp     r6, #0
    bpl     4f
    lsl     r7, r6, #31
    lsr     r6, r6, #1
    add     r4, r4, #1
    b       .Ladd_round
4:
    clz     r12, r6
    subs    r12, r12, #1
    beq     .Ladd_round
    lsl     r6, r6, r12
    rsb     lr, r12, #32
    lsr     lr, r7, lr
    orr     r6, r6, lr
    lsl     r7, r7, r12
    sub     r4, r4, r12
.Ladd_round:
    @ The result's 53 bits are r6:r7 >> 10; the ten below decide the rounding.
    lsl     r12, r7, #22
    lsr     r7, r7, #10
    orr     r7, r7, r6, lsl #22
    lsr     r6, r6, #10
    @ Up when above half, or at half with an odd last bit (ties to even).
    and     lr, r7, #1
    orr     r12, r12, lr
    cmp     r12, #0x80000000
    bls     5f
    adds    r7, r7, #1
    adc     r6, r6, #0
5:
    @ A normal result only (exponent 1..=2045 before a rounding carry); the carry of a
    @ rounding up adds into the exponent field by itself.
    sub     r4, r4, #1
    movw    r12, #2045
    cmp     r4, r12
    bhs     .Ladd_slow
    add     r6, r6, r4, lsl #20
    and     r1, r1, #0x80000000
    orr     r1, r1, r6
    mov     r0, r7
    pop     {{r4-r9, pc}}
.Ladd_zero:
    @ x - x is +0 when rounding to nearest.
    movs    r0, #0
    movs    r1, #0
    pop     {{r4-r9, pc}}
.Ladd_special:
    @ A zero, a subnormal, an infinity or a NaN. Zeros are common (a derivative's
    @ zero parts) and simple: x + 0 is x, 0 + x is x, 0 + 0 is -0 only for -0 + -0.
    orrs    r6, r2, r3, lsl #1
    beq     6f
    orrs    r6, r0, r1, lsl #1
    bne     .Ladd_slow
    @ a is a zero, b is not: b, unless it is a NaN.
    cmp     r5, r12
    bls     7f
    orrs    r6, r2, r3, lsl #12
    bne     .Ladd_slow
7:
    mov     r0, r2
    mov     r1, r3
    pop     {{r4-r9, pc}}
6:
    @ b is a zero: a + b is a, unless a is a NaN or a zero.
    orrs    r6, r0, r1, lsl #1
    beq     8f
    cmp     r4, r12
    bls     9f
    orrs    r6, r0, r1, lsl #12
    bne     .Ladd_slow
9:
    pop     {{r4-r9, pc}}
8:
    and     r1, r1, r3
    pop     {{r4-r9, pc}}
.Ladd_slow:
    pop     {{r4-r9, lr}}
    b       __adddf3
    .size __aeabi_dadd, . - __aeabi_dadd

    .section .text.__aeabi_dmul,"ax",%progbits
    .global __aeabi_dmul
    .type __aeabi_dmul,%function
    .thumb_func
__aeabi_dmul:
    @ a = r1:r0, b = r3:r2; the result in r1:r0. r0-r3 are kept for the slow path.
    both_normal_or .Lmul_special
    @ The significands with their implicit bit, shifted left by 11 (leading bit at 63).
    lsl     r4, r1, #11
    orr     r4, r4, r0, lsr #21
    orr     r4, r4, #0x80000000
    lsl     r5, r0, #11
    lsl     r6, r3, #11
    orr     r6, r6, r2, lsr #21
    orr     r6, r6, #0x80000000
    lsl     r7, r2, #11
    @ The 128-bit product lr:r12:r9:r8 of r4:r5 and r6:r7.
    umull   r8, r9, r5, r7
    umull   r12, lr, r4, r7
    umaal   r9, r12, r5, r6
    umaal   r12, lr, r4, r6
    @ The exponent: ea + eb - 1022 if the product reached bit 127, else one less.
    ubfx    r4, r1, #20, #11
    ubfx    r5, r3, #20, #11
    add     r4, r4, r5
    cmp     lr, #0
    bmi     1f
    lsls    r9, r9, #1
    adcs    r12, r12, r12
    adc     lr, lr, lr
    sub     r4, r4, #1
1:
    orr     r8, r8, r9
    subw    r4, r4, #1022
    @ The result's 53 bits are lr:r12 >> 11; the eleven below, and r8, decide rounding.
    lsr     r5, lr, #11
    lsl     r6, lr, #21
    orr     r6, r6, r12, lsr #11
    lsl     r7, r12, #21
    cmp     r8, #0
    it      ne
    orrne   r7, r7, #1
    and     r9, r6, #1
    orr     r7, r7, r9
    cmp     r7, #0x80000000
    bls     2f
    adds    r6, r6, #1
    adc     r5, r5, #0
2:
    sub     r4, r4, #1
    movw    r12, #2045
    cmp     r4, r12
    bhs     .Lmul_slow
    add     r5, r5, r4, lsl #20
    eor     r9, r1, r3
    and     r9, r9, #0x80000000
    orr     r1, r5, r9
    mov     r0, r6
    pop     {{r4-r9, pc}}
.Lmul_special:
    @ A zero times anything finite is a zero of the product's sign.
    orrs    r6, r0, r1, lsl #1
    beq     3f
    orrs    r6, r2, r3, lsl #1
    bne     .Lmul_slow
    cmp     r4, r12
    bhi     .Lmul_slow
    b       4f
3:
    cmp     r5, r12
    bhi     .Lmul_slow
4:
    eor     r1, r1, r3
    and     r1, r1, #0x80000000
    movs    r0, #0
    pop     {{r4-r9, pc}}
.Lmul_slow:
    pop     {{r4-r9, lr}}
    b       __muldf3
    .size __aeabi_dmul, . - __aeabi_dmul
"#
);
