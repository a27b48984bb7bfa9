"""Compiled dense linear algebra shared by the servo kernel and the plant, and ``compiled``.

Nothing here knows the controller: plain loops over C-contiguous arrays given by the
caller (nothing is allocated), compiled by :data:`compiled` (numba's ``njit`` with
``cache=True``, IEEE arithmetic, no runtime). :mod:`cartesian_lq._rk4` (the plant) and
the servo kernel (:mod:`cartesian_lq._compiled.servo`) import from here.
"""

from __future__ import annotations

import hashlib
import math
import os
import warnings
from functools import partial
from pathlib import Path

import numba
from numba import njit

__all__ = [
    "CACHE_KEYED_ON_ALL_SOURCES",
    "SlowKernelWarning",
    "StaleCacheWarning",
    "all_finite",
    "backward",
    "backward_vector",
    "cholesky",
    "compiled",
    "copy1",
    "copy2",
    "forward_in_place",
    "forward_vector",
    "gemm",
    "gemm_t",
    "kernel_source_stamp",
    "kernel_sources",
    "lu_solve_many",
    "product",
    "vecmat",
]


class SlowKernelWarning(UserWarning):
    """numba lacks the private option that compiles the kernels without its runtime.

    The kernels then run with numba's reference counting of every array view, markedly
    slower (the measured cost is in ``benchmarks/README.md``); the results are the same.
    """


def _runtime_switch() -> dict[str, bool]:
    """``{"_nrt": False}`` where numba has its private switch for code without its runtime."""
    try:
        from numba.core.cpu import CPUTargetOptions
    except ImportError:
        return {}
    return {"_nrt": False} if hasattr(CPUTargetOptions, "_nrt") else {}


_WITHOUT_RUNTIME = _runtime_switch()
if not _WITHOUT_RUNTIME:  # checked once, at import: say so rather than run slower silently
    warnings.warn(
        f"numba {numba.__version__} has no '_nrt' target option (numba.core.cpu."
        "CPUTargetOptions): cartesian_lq's kernels are compiled with numba's runtime "
        "and runs markedly slower (see benchmarks/README.md), with the same results. "
        "A numba with the option (0.68 has it) restores the speed.",
        SlowKernelWarning,
        stacklevel=2,
    )


class StaleCacheWarning(UserWarning):
    """numba's cache locators are not where this numba was expected to keep them.

    Without them a kernel cached before an edit of another kernel module (an inlined
    stage, a dense helper, the chart policy) may be loaded unchanged: clear the
    ``__pycache__`` folders (or ``NUMBA_CACHE_DIR``) after editing the compiled code.
    """


def kernel_sources() -> tuple[Path, ...]:
    """The files whose code the compiled kernels contain: ``_compiled/``, ``_rk4``, ``charts``.

    numba inlines the stages and links the helpers it calls into each cached kernel, but
    keys the cache on the kernel's own file only; :func:`kernel_source_stamp` of these
    files is added to every kernel's key (:func:`_install_cache_locators`).
    """
    package = Path(__file__).resolve().parent.parent
    return (
        *sorted((package / "_compiled").glob("*.py")),
        package / "_rk4.py",
        package / "charts.py",
    )


def kernel_source_stamp(paths: tuple[Path, ...] | None = None) -> str:
    """SHA-256 of the names and contents of ``paths`` (default :func:`kernel_sources`)."""
    digest = hashlib.sha256()
    for path in kernel_sources() if paths is None else paths:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _install_cache_locators() -> bool:
    """Key the numba cache of every kernel on all of :func:`kernel_sources`.

    numba picks a cache locator per function from ``CacheImpl._locator_classes``; the two
    that serve this package (``NUMBA_CACHE_DIR``, else the ``__pycache__`` beside the
    source) get subclasses, placed first, that claim only the kernel files and add the
    stamp to the source stamp numba compares: an edit of any kernel file invalidates
    every kernel's cache. A private numba interface, so looked up; False (and a
    :class:`StaleCacheWarning`) where it is missing.
    """
    try:
        from numba.core import caching

        registry = caching.CacheImpl._locator_classes
        bases = (caching.UserProvidedCacheLocator, caching.InTreeCacheLocator)
    except (ImportError, AttributeError):
        warnings.warn(
            f"numba {numba.__version__} keeps its cache locators elsewhere: a cached "
            "cartesian_lq kernel is not recompiled when another kernel module changes",
            StaleCacheWarning,
            stacklevel=2,
        )
        return False
    if any(getattr(cls, "_cartesian_lq", False) for cls in registry):
        return True
    files = {os.path.realpath(path) for path in kernel_sources()}
    stamp = kernel_source_stamp()

    def stamped(base: type) -> type:
        class Locator(base):
            _cartesian_lq = True

            @classmethod
            def from_function(cls, py_func, py_file):
                if os.path.realpath(py_file) not in files:
                    return None
                return super().from_function(py_func, py_file)

            def get_source_stamp(self):
                return (super().get_source_stamp(), stamp)

        Locator.__name__ = Locator.__qualname__ = f"Stamped{base.__name__}"
        return Locator

    registry[:0] = [stamped(base) for base in bases]
    return True


CACHE_KEYED_ON_ALL_SOURCES = _install_cache_locators()
"""Whether every kernel's cache is keyed on all kernel files (numba's locators found)."""

compiled = partial(njit, cache=True, **_WITHOUT_RUNTIME)
"""numba's ``njit`` as the kernels use it: cached machine code, and no runtime.

The kernels allocate nothing (every array comes from the caller), so they need none of
numba's runtime; without it numba emits no reference counting of the array views
(atomic increments and decrements, ~40 per Riccati pass; the measured gain is in
``benchmarks/README.md``). The switch is private to numba: on a numba without it the
import warns (:class:`SlowKernelWarning`) and uses plain ``njit``.
"""


# ------------------------------------------------------------------- dense helpers
# Plain loops over C-contiguous arrays. Inner loops run over whole rows taken as 1-D
# views (C[i], B[k]) from column 0, so that numba can drop its negative-index checks and
# LLVM vectorises them (offsets in the inner index cost a factor 5). The sums run four
# terms at a time in a fixed order: IEEE arithmetic, no reassociation by the compiler.
# The helpers stay calls (inlining gemm, gemm_t and cholesky gains little per pass
# and multiplies the cold compile of the servo step). Loops of 7 or 14 are too short for LLVM's
# 8-wide vectorised bodies, so they run as scalar code.


@compiled
def gemm(C, c_row, A, a_row, a_col, B, b_row, n, K, r, alpha):
    """C[c_row+i, j] += alpha Σ_k A[a_row+i, a_col+k] B[b_row+k, j], i < n, k < K, j < r."""
    for i in range(n):
        c = C[c_row + i]
        a = A[a_row + i]
        k = 0
        while k + 4 <= K:
            a0 = alpha * a[a_col + k]
            a1 = alpha * a[a_col + k + 1]
            a2 = alpha * a[a_col + k + 2]
            a3 = alpha * a[a_col + k + 3]
            b0 = B[b_row + k]
            b1 = B[b_row + k + 1]
            b2 = B[b_row + k + 2]
            b3 = B[b_row + k + 3]
            for j in range(r):
                c[j] += a0 * b0[j] + a1 * b1[j] + a2 * b2[j] + a3 * b3[j]
            k += 4
        while k < K:
            a0 = alpha * a[a_col + k]
            b0 = B[b_row + k]
            for j in range(r):
                c[j] += a0 * b0[j]
            k += 1


@compiled
def gemm_t(C, A, a_row, a_col, B, b_row, n, K, r, alpha, upper):
    """C[i, j] += alpha Σ_k A[a_row+k, a_col+i] B[b_row+k, j] (j >= i only if upper)."""
    k = 0
    while k + 4 <= K:
        x0 = A[a_row + k]
        x1 = A[a_row + k + 1]
        x2 = A[a_row + k + 2]
        x3 = A[a_row + k + 3]
        b0 = B[b_row + k]
        b1 = B[b_row + k + 1]
        b2 = B[b_row + k + 2]
        b3 = B[b_row + k + 3]
        for i in range(n):
            a0 = alpha * x0[a_col + i]
            a1 = alpha * x1[a_col + i]
            a2 = alpha * x2[a_col + i]
            a3 = alpha * x3[a_col + i]
            # rows from column j0 taken as views: the inner index starts at 0 (no
            # negative-index test, vectorised), a start of i if upper else 0 does not
            j0 = i if upper else 0
            c = C[i, j0:r]
            d0, d1, d2, d3 = b0[j0:r], b1[j0:r], b2[j0:r], b3[j0:r]
            for j in range(r - j0):
                c[j] += a0 * d0[j] + a1 * d1[j] + a2 * d2[j] + a3 * d3[j]
        k += 4
    while k < K:
        x0 = A[a_row + k]
        b0 = B[b_row + k]
        for i in range(n):
            a0 = alpha * x0[a_col + i]
            j0 = i if upper else 0
            c = C[i, j0:r]
            d0 = b0[j0:r]
            for j in range(r - j0):
                c[j] += a0 * d0[j]
        k += 1


@compiled
def cholesky(S, C):
    """Lower Cholesky factor C of S (only the lower triangle of S is read); False if not PD."""
    n = S.shape[0]
    for j in range(n):
        d = S[j, j]
        for k in range(j):
            d -= C[j, k] * C[j, k]
        if not d > 0.0:
            return False
        d = math.sqrt(d)
        C[j, j] = d
        for i in range(j + 1, n):
            t = S[i, j]
            for k in range(j):
                t -= C[i, k] * C[j, k]
            C[i, j] = t / d
        for i in range(j):
            C[i, j] = 0.0
    return True


@compiled(inline="always")  # numba IR inlining: no call of 20 arguments per row
def forward_in_place(C, X):
    """X ← C⁻¹ X for lower triangular C (n, n) and X (n, r), column by column of C.

    Each row, once final, is subtracted from the rows below it: whole-row updates from
    column 0 and no call of :func:`_gemm` per row (the row-by-row form did that).
    """
    n, r = X.shape
    for i in range(n):
        x = X[i]
        d = 1.0 / C[i, i]
        for j in range(r):
            x[j] *= d
        for below in range(i + 1, n):
            a = -C[below, i]
            y = X[below]
            for j in range(r):
                y[j] += a * x[j]


@compiled
def backward(C, B, X):
    """X = C⁻ᵀ B for lower triangular C (n, n) and B (n, r)."""
    n, r = B.shape
    for step in range(n):
        i = n - 1 - step
        x = X[i]
        b = B[i]
        for j in range(r):
            x[j] = b[j]
        for k in range(i + 1, n):
            c = C[k, i]
            xk = X[k]
            for j in range(r):
                x[j] -= c * xk[j]
        d = 1.0 / C[i, i]
        for j in range(r):
            x[j] *= d


@compiled
def forward_vector(C, b, x):
    """X = C⁻¹ b for lower triangular C (n, n) and b (n,)."""
    n = b.shape[0]
    for i in range(n):
        t = b[i]
        for k in range(i):
            t -= C[i, k] * x[k]
        x[i] = t / C[i, i]


@compiled
def backward_vector(C, b, x):
    """X = C⁻ᵀ b for lower triangular C (n, n) and b (n,)."""
    n = b.shape[0]
    for i in range(n - 1, -1, -1):
        t = b[i]
        for k in range(i + 1, n):
            t -= C[k, i] * x[k]
        x[i] = t / C[i, i]


@compiled
def vecmat(y, x, B, K, r):
    """y[j] += Σ_k x[k] B[k, j], k < K, j < r: B x for a symmetric B, as row updates.

    A dot product per entry (y[i] = Σ_k B[i, k] x[k]) is a chain of dependent additions;
    here each step updates all of y (vectorised) and the entries' chains are independent.
    """
    k = 0
    while k + 4 <= K:
        a0, a1, a2, a3 = x[k], x[k + 1], x[k + 2], x[k + 3]
        b0, b1, b2, b3 = B[k], B[k + 1], B[k + 2], B[k + 3]
        for j in range(r):
            y[j] += a0 * b0[j] + a1 * b1[j] + a2 * b2[j] + a3 * b3[j]
        k += 4
    while k < K:
        a0 = x[k]
        b0 = B[k]
        for j in range(r):
            y[j] += a0 * b0[j]
        k += 1


# ------------------------------------------------------------------------ workspace


@compiled
def lu_solve_many(A, B):
    """B ← A⁻¹ B by LU with partial pivoting, A (n, n) overwritten, B (n, r).

    Returns False (B partly overwritten) if A is exactly singular.
    """
    n, r = B.shape
    for j in range(n):
        pivot = j
        big = abs(A[j, j])
        for i in range(j + 1, n):
            if abs(A[i, j]) > big:
                big = abs(A[i, j])
                pivot = i
        if big == 0.0:
            return False
        if pivot != j:
            for k in range(n):
                t = A[j, k]
                A[j, k] = A[pivot, k]
                A[pivot, k] = t
            for k in range(r):
                t = B[j, k]
                B[j, k] = B[pivot, k]
                B[pivot, k] = t
        d = 1.0 / A[j, j]
        bj = B[j]
        for i in range(j + 1, n):
            f = A[i, j] * d
            if f != 0.0:
                for k in range(j + 1, n):
                    A[i, k] -= f * A[j, k]
                bi = B[i]
                for k in range(r):
                    bi[k] -= f * bj[k]
    for i in range(n - 1, -1, -1):
        bi = B[i]
        for k in range(i + 1, n):
            a = A[i, k]
            bk = B[k]
            for c in range(r):
                bi[c] -= a * bk[c]
        d = 1.0 / A[i, i]
        for c in range(r):
            bi[c] *= d
    return True


@compiled
def product(C, A, B):
    """C = A B for square (n, n) arrays, C distinct from A and B."""
    n = A.shape[0]
    for i in range(n):
        c = C[i]
        for j in range(n):
            c[j] = 0.0
    gemm(C, 0, A, 0, 0, B, 0, n, n, n, 1.0)


@compiled(inline="always")
def copy1(a, b):
    """b[:] = a for vectors, as a loop (a slice assignment may ask the runtime for a copy)."""
    for i in range(a.shape[0]):
        b[i] = a[i]


@compiled(inline="always")
def copy2(a, b):
    """b[:, :] = a for matrices, as a loop."""
    for i in range(a.shape[0]):
        x, y = a[i], b[i]
        for j in range(a.shape[1]):
            y[j] = x[j]


@compiled(inline="always")  # numba IR inlining: no call, no copies
def all_finite(a):
    """Whether every entry of the 1-D array a is finite."""
    for i in range(a.shape[0]):
        if not math.isfinite(a[i]):
            return False
    return True
