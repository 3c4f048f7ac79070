"""A vectorisable single-precision exp for the pair loop: range reduction and a degree-6 polynomial.

exp(z) = 2^n exp(w) with n = round(z / ln 2) and w = z - n ln 2 in
[-ln 2 / 2, ln 2 / 2] (ln 2 split in two constants, Cody & Waite, so w keeps
float32 precision); exp(w) is its degree-6 Taylor polynomial (truncation
under (ln 2 / 2)^7 / 7! = 1.2e-7) and 2^n is built from its exponent bits
(:func:`pow2`). Relative error below 4e-7 (~3 float32 ulp) for |z| <= 48,
the range of :data:`.forces.EXP_RANGE` (checked in the tests). Branch-free
and call-free, so a loop over float32 pairs vectorises 8 wide on AVX2.
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from ._vectors import FASTMATH

#: relative error bound of :func:`exp32` on |z| <= 48 (tested)
EXP32_RTOL = 4e-7

_LOG2E = np.float32(1.0 / math.log(2.0))
#: ln 2 = _LN2_HI + _LN2_LO, _LN2_HI with 9 significant bits, so n * _LN2_HI is exact for |n| < 2^15
_LN2_HI = np.float32(0.693359375)
_LN2_LO = np.float32(math.log(2.0) - 0.693359375)
_COEF = tuple(np.float32(1.0 / math.factorial(k)) for k in range(7))


#: (integer type, exponent bias, mantissa bits, float type) of each float type :func:`pow2` takes
_LAYOUT = {
    types.float32: (ir.IntType(32), 127, 23, ir.FloatType()),
    types.float64: (ir.IntType(64), 1023, 52, ir.DoubleType()),
}


@intrinsic
def pow2(typingctx, n):
    """2^n for a float32 (float64) ``n`` holding an integer in [-126, 127] ([-1022, 1023]), from its exponent bits."""
    if n not in _LAYOUT:
        return None
    int_t, bias, shift, float_t = _LAYOUT[n]

    def codegen(context, builder, signature, args):
        biased = builder.add(builder.fptosi(args[0], int_t), ir.Constant(int_t, bias))
        return builder.bitcast(builder.shl(biased, ir.Constant(int_t, shift)), float_t)

    return n(n), codegen


@njit(inline="always", fastmath=FASTMATH, cache=True)
def exp32(z):
    """exp(z) of a float32 ``z`` with |z| <= 48 (float32; relative error < :data:`EXP32_RTOL`)."""
    n = np.floor(z * _LOG2E + np.float32(0.5))
    w = (z - n * _LN2_HI) - n * _LN2_LO
    p = _COEF[6]
    for k in range(5, -1, -1):
        p = p * w + _COEF[k]
    return p * pow2(n)
