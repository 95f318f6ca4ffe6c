/* Included first by every model.c: IEEE double arithmetic exactly as written,
 * no fused multiply-add, whatever flags the host's build uses, so the C
 * evaluates each expression like Python does (bit-identical outputs). */
#ifndef ADXL_FP_EXACT_H
#define ADXL_FP_EXACT_H
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#elif defined(_MSC_VER)
#pragma fp_contract(off)
#endif
#endif
