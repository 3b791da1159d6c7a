"""Compiled per-tick recursions of the periodic Riccati fast path (core.periodic.riccati).

The backward pass in Joseph form and the composition of the h tick maps into the
one-period map are recursions over the ticks: each tick needs the previous one,
so they cannot be batched over the period. Written with numpy they spend most of
their time in the overhead of 20-odd small array calls per tick (28 x 28 and
28 x 4 products, a 4 x 4 Cholesky factor); compiled (core.jit, no fast-math) they
run the same arithmetic without it: the pass on the paper-sized plant took
274 us against numpy's 778 us (benchmarks/bench_h2syn.py).

Why plain loops and not ``@`` inside the kernels: numba compiles a matrix product
once per combination of memory layouts, about half a second each, which made a
kernel of the pass alone take 7.4 s to compile cold; the loops below compile in a
fraction of that, and at these sizes run as fast as OpenBLAS behind numpy's call
overhead. Their summation order is not OpenBLAS's, so results differ from a numpy
evaluation of the same formulas by round-off (a few units of 1e-16 relative per
product).

Convention. Per-tick sizes vary (multi-rate sampling: the dual of the filter has
one input per sampled channel), so the data come padded: B (h, n, mmax),
C (h, pmax, n), D (h, pmax, mmax), with ``m[k]``, ``p[k]`` the sizes used at
tick k; the padding is never read. Kernels report a factor that is not positive
definite by their integer return code (0 = success, else 1 + the tick), and the
caller raises numpy.linalg.LinAlgError, so that the fast path's guard treats it as
any other failed factorization.
"""

from __future__ import annotations

import numpy as np

from core.jit import jit

__all__ = ["condense", "doubling", "joseph_sweep", "monodromy", "period_map", "plain_residuals"]


@jit
def _mm(a, b, out, rows, inner, cols):
    """out[:rows, :cols] = a[:rows, :inner] @ b[:inner, :cols] (row-major i-k-j order, contiguous inner loop)."""
    for i in range(rows):
        for j in range(cols):
            out[i, j] = 0.0
        for k in range(inner):
            aik = a[i, k]
            for j in range(cols):
                out[i, j] += aik * b[k, j]


@jit
def _mm_tn(a, b, out, rows, inner, cols):
    """out[:rows, :cols] = a[:inner, :rows]' @ b[:inner, :cols]."""
    for i in range(rows):
        for j in range(cols):
            out[i, j] = 0.0
    for k in range(inner):
        for i in range(rows):
            aki = a[k, i]
            for j in range(cols):
                out[i, j] += aki * b[k, j]


@jit
def _inverse_cholesky(S, out, m) -> bool:
    """out[:m, :m] = L^{-1}, S[:m, :m] = L L' (lower triangle of S read), False when S is not positive definite.

    The factor by the Cholesky-Banachiewicz rows, then the inverse of the triangle by forward
    substitution (LAPACK's dpotrf + dtrtri). Then S^{-1} R = L^{-T} (L^{-1} R) is two products and
    M S^{-1} M' = (M L^{-T})(M L^{-T})' a Gram matrix. The accuracy is that of a Cholesky solve with
    an explicit triangular inverse: relative error about cond(S) eps, as for LU.
    """
    L = np.zeros((m, m))
    for j in range(m):
        s = S[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:  # also False for NaN
            return False
        d = np.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, m):
            t = S[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / d
    for i in range(m):
        for j in range(m):
            out[i, j] = 0.0
    for j in range(m):
        out[j, j] = 1.0 / L[j, j]
        for i in range(j + 1, m):
            t = 0.0
            for k in range(j, i):
                t -= L[i, k] * out[k, j]
            out[i, j] = t / L[i, i]
    return True


@jit
def joseph_sweep(A, B, C, D, DD, DC, m, p, X0, X):
    """X[k] for k = h-1, ..., 0 from X_h = X0: X_k = (A + B F)' X_{k+1} (A + B F) + (C + D F)'(C + D F), symmetrized.

    F_k = -(D'D + B'X_{k+1}B)^{-1}(B'X_{k+1}A + D'C), the inverse through the Cholesky factor
    (core.periodic.riccati._sweep, which documents the pass). DD[k] = D_k'D_k, DC[k] = D_k'C_k
    (padded like B and D). Returns 0, or 1 + k when D_k'D_k + B_k'X_{k+1}B_k is not positive
    definite at tick k (X far from a solution).
    """
    h, n = A.shape[0], A.shape[1]
    mmax = B.shape[2]
    pmax = C.shape[1]
    Xn = X0.copy()
    XB = np.empty((n, mmax))
    S = np.empty((mmax, mmax))
    Li = np.empty((mmax, mmax))
    T = np.empty((mmax, n))
    U = np.empty((mmax, n))
    F = np.empty((mmax, n))
    Acl = np.empty((n, n))
    Ccl = np.empty((pmax, n))
    XA = np.empty((n, n))
    Xk = np.empty((n, n))
    for k in range(h - 1, -1, -1):
        mk, pk = m[k], p[k]
        Ak, Bk, Ck, Dk = A[k], B[k], C[k], D[k]
        for i in range(n):
            for j in range(n):
                Acl[i, j] = Ak[i, j]
        for i in range(pk):
            for j in range(n):
                Ccl[i, j] = Ck[i, j]
        if mk > 0:
            _mm(Xn, Bk, XB, n, n, mk)
            _mm_tn(Bk, XB, S, mk, n, mk)
            for i in range(mk):
                for j in range(mk):
                    S[i, j] += DD[k, i, j]
            if not _inverse_cholesky(S, Li, mk):
                return 1 + k
            _mm_tn(XB, Ak, T, mk, n, n)  # B'X A
            for i in range(mk):
                for j in range(n):
                    T[i, j] += DC[k, i, j]
            _mm(Li, T, U, mk, mk, n)  # L^{-1} (.)
            _mm_tn(Li, U, F, mk, mk, n)  # L^{-T} L^{-1} (.)
            for i in range(mk):
                for j in range(n):
                    F[i, j] = -F[i, j]
            for i in range(n):
                for q in range(mk):
                    b = Bk[i, q]
                    for j in range(n):
                        Acl[i, j] += b * F[q, j]
            for i in range(pk):
                for q in range(mk):
                    d = Dk[i, q]
                    for j in range(n):
                        Ccl[i, j] += d * F[q, j]
        _mm(Xn, Acl, XA, n, n, n)
        _mm_tn(Acl, XA, Xk, n, n, n)
        for q in range(pk):
            for i in range(n):
                c = Ccl[q, i]
                for j in range(n):
                    Xk[i, j] += c * Ccl[q, j]
        for i in range(n):
            for j in range(i, n):
                v = 0.5 * (Xk[i, j] + Xk[j, i])
                Xn[i, j] = v
                Xn[j, i] = v
                X[k, i, j] = v
                X[k, j, i] = v
    return 0


@jit
def period_map(At, Bt, Ht, m, A, G, H):
    """The one-period map X_h -> X_0 = map_0(map_1(... map_{h-1}(X_h))) of the tick maps X -> Ht + At' X (I + Bt Bt' X)^{-1} At.

    Written into A, G, H (the map X -> H + A' X (I + G X)^{-1} A). Composed one tick at a
    time, outermost last, through the Woodbury identity (core.periodic.riccati._compose_tick,
    which derives it): an m_k x m_k Cholesky factor of I + Bt'H Bt per tick. Returns 0, or
    1 + k when that factor is not positive definite at tick k.
    """
    h, n = At.shape[0], At.shape[1]
    mmax = Bt.shape[2]
    last = h - 1
    mk = m[last]
    for i in range(n):
        for j in range(n):
            A[i, j] = At[last, i, j]
            H[i, j] = Ht[last, i, j]
            s = 0.0
            for q in range(mk):
                s += Bt[last, i, q] * Bt[last, j, q]
            G[i, j] = s
    for i in range(n):
        for j in range(i + 1, n):
            v = 0.5 * (G[i, j] + G[j, i])
            G[i, j] = v
            G[j, i] = v
    HB = np.empty((n, mmax))
    S = np.empty((mmax, mmax))
    Li = np.empty((mmax, mmax))
    Bl = np.empty((n, mmax))
    HBl = np.empty((n, mmax))
    T = np.empty((mmax, n))
    WA = np.empty((n, n))
    V = np.empty((n, mmax))
    HWA = np.empty((n, n))
    K = np.empty((n, n))
    An = np.empty((n, n))
    for k in range(h - 2, -1, -1):
        mk = m[k]
        A1, B1, H1 = At[k], Bt[k], Ht[k]
        for i in range(n):
            for j in range(n):
                WA[i, j] = A1[i, j]
        if mk > 0:
            _mm(H, B1, HB, n, n, mk)
            _mm_tn(B1, HB, S, mk, n, mk)
            for i in range(mk):
                S[i, i] += 1.0
            if not _inverse_cholesky(S, Li, mk):
                return 1 + k
            # Bl = B1 L^{-T}: Bl[i, j] = sum_q B1[i, q] Li[j, q]
            for i in range(n):
                for j in range(mk):
                    s = 0.0
                    for q in range(j + 1):
                        s += B1[i, q] * Li[j, q]
                    Bl[i, j] = s
                    t = 0.0
                    for q in range(j + 1):
                        t += HB[i, q] * Li[j, q]
                    HBl[i, j] = t
            _mm_tn(HBl, A1, T, mk, n, n)  # (H Bl)' A1
            for i in range(n):
                for q in range(mk):
                    b = Bl[i, q]
                    for j in range(n):
                        WA[i, j] -= b * T[q, j]
            _mm(A, Bl, V, n, n, mk)
            for i in range(n):
                for j in range(n):
                    s = 0.0
                    for q in range(mk):
                        s += V[i, q] * V[j, q]
                    G[i, j] += s
        _mm(H, WA, HWA, n, n, n)
        _mm_tn(A1, HWA, K, n, n, n)
        for i in range(n):
            for j in range(i, n):
                v = 0.5 * (K[i, j] + K[j, i])
                H[i, j] = H1[i, j] + v
                if j != i:
                    H[j, i] = H1[j, i] + v
        _mm(A, WA, An, n, n, n)
        for i in range(n):
            for j in range(n):
                A[i, j] = An[i, j]
    return 0


@jit
def _lu_solve(W, R, n, cols) -> bool:
    """R[:n, :cols] <- W^{-1} R by Gaussian elimination with partial pivoting (W overwritten), False when W is singular.

    As LAPACK's dgesv (numpy.linalg.solve) decides it: a pivot that is exactly zero.
    """
    for c in range(n):
        piv = c
        big = abs(W[c, c])
        for i in range(c + 1, n):
            v = abs(W[i, c])
            if v > big:
                big, piv = v, i
        if big == 0.0 or big != big:  # exactly singular, or NaN
            return False
        if piv != c:
            for j in range(n):
                W[c, j], W[piv, j] = W[piv, j], W[c, j]
            for j in range(cols):
                R[c, j], R[piv, j] = R[piv, j], R[c, j]
        d = W[c, c]
        for i in range(c + 1, n):
            f = W[i, c] / d
            if f != 0.0:
                W[i, c] = f
                for j in range(c + 1, n):
                    W[i, j] -= f * W[c, j]
                for j in range(cols):
                    R[i, j] -= f * R[c, j]
    for c in range(n - 1, -1, -1):
        d = W[c, c]
        for j in range(cols):
            R[c, j] /= d
        for i in range(c):
            f = W[i, c]
            if f != 0.0:
                for j in range(cols):
                    R[i, j] -= f * R[c, j]
    return True


@jit
def doubling(A, G, H, maxit) -> int:
    """The stabilizing solution of X = H + A' X (I + G X)^{-1} A by structure-preserving doubling, left in H.

    Each step composes the map with itself (core.periodic.riccati._compose gives the formulas:
    W = I + G H, A <- A W^{-1} A, G <- G + A W^{-1} G A', H <- H + A' H W^{-1} A, the two solves
    with W as one elimination). A, G, H are overwritten. Returns the number of steps when H has
    settled (||H_new - H||_F <= 1e-15 ||H_new||_F) and ||A||_F <= 1e-8 (A_k -> 0 like rho^(2^k)
    exactly when the fixed point is stabilizing); 0 when W is singular, a value is not finite, or
    ``maxit`` steps did not converge (core.periodic.riccati._sda).
    """
    n = A.shape[0]
    W = np.empty((n, n))
    R = np.empty((n, 2 * n))
    WA = np.empty((n, n))
    WG = np.empty((n, n))
    T = np.empty((n, n))
    An = np.empty((n, n))
    Gn = np.empty((n, n))
    K = np.empty((n, n))
    for step in range(1, maxit + 1):
        _mm(G, H, W, n, n, n)
        for i in range(n):
            W[i, i] += 1.0
            for j in range(n):
                R[i, j] = A[i, j]
                R[i, n + j] = G[i, j]
        if not _lu_solve(W, R, n, 2 * n):
            return 0
        for i in range(n):
            for j in range(n):
                WA[i, j] = R[i, j]
                WG[i, j] = R[i, n + j]
        _mm(A, WG, T, n, n, n)  # A W^{-1} G
        for i in range(n):  # Gn = G + (A W^{-1} G) A'
            for j in range(n):
                s = 0.0
                for q in range(n):
                    s += T[i, q] * A[j, q]
                Gn[i, j] = s
        for i in range(n):
            for j in range(i, n):
                v = 0.5 * (Gn[i, j] + Gn[j, i])
                Gn[i, j] = G[i, j] + v
                Gn[j, i] = G[j, i] + v
        _mm(H, WA, T, n, n, n)
        _mm_tn(A, T, K, n, n, n)  # A' H W^{-1} A
        _mm(A, WA, An, n, n, n)
        dn = 0.0
        hn = 0.0
        finite = True
        for i in range(n):
            for j in range(i, n):
                v = 0.5 * (K[i, j] + K[j, i])
                a = H[i, j] + v
                b = H[j, i] + v
                if not (np.isfinite(a) and np.isfinite(b)):
                    finite = False
                dn += (a - H[i, j]) ** 2
                hn += a * a
                if j != i:
                    dn += (b - H[j, i]) ** 2
                    hn += b * b
                H[i, j] = a
                H[j, i] = b
        if not finite:
            return 0
        an = 0.0
        for i in range(n):
            for j in range(n):
                A[i, j] = An[i, j]
                G[i, j] = Gn[i, j]
                an += An[i, j] * An[i, j]
        if np.sqrt(dn) <= 1e-15 * max(np.sqrt(hn), 1e-300) and np.sqrt(an) <= 1e-8:
            return step
    return 0


@jit
def _fro(M, n) -> float:
    s = 0.0
    for i in range(n):
        for j in range(n):
            s += M[i, j] * M[i, j]
    return np.sqrt(s)


@jit
def plain_residuals(A, B, C, D, DD, DC, CC, m, p, X, F, H, Acl, R, res) -> int:
    """The plain-form right-hand side A'X_{k+1}A + C'C - G H^{-1} G' at every tick, and its relative residual.

    core.periodic.riccati._evaluate documents the formula and why it is the plain form (a check of
    X by a formula other than the Joseph form it was built with). Per tick k, X_{k+1} = X[(k+1) % h]:
    H[k] = D'D + B'X_{k+1}B (symmetrized), G = A'X_{k+1}B + C'D, F[k] = -H^{-1} G' (Gaussian
    elimination with partial pivoting, as numpy.linalg.solve), Acl[k] = A + B F, R[k] =
    A'XA + C'C - G H^{-1} G' - X_k (symmetrized, G H^{-1} G' = -G F symmetrized), res[k] =
    ||R||_F / (||X_k||_F + ||A'XA||_F + ||C'C||_F + ||G H^{-1} G'||_F), 0 when that sum is 0.
    CC[k] = C'C. F and H are padded (h, mmax, n), (h, mmax, mmax); only [:m[k]] is written.
    Returns 0, or 1 + k when H is exactly singular at tick k.
    """
    h, n = A.shape[0], A.shape[1]
    mmax = B.shape[2]
    XB = np.empty((n, mmax))
    Hc = np.empty((mmax, mmax))
    G = np.empty((n, mmax))
    Ft = np.empty((mmax, n))
    GHG = np.empty((n, n))
    XA = np.empty((n, n))
    AXA = np.empty((n, n))
    for k in range(h):
        mk = m[k]
        Xn = X[(k + 1) % h]
        Ak, Bk = A[k], B[k]
        _mm(Xn, Ak, XA, n, n, n)
        _mm_tn(Ak, XA, AXA, n, n, n)
        for i in range(n):
            for j in range(n):
                GHG[i, j] = 0.0
                Acl[k, i, j] = Ak[i, j]
        if mk > 0:
            _mm(Xn, Bk, XB, n, n, mk)
            _mm_tn(Bk, XB, Hc, mk, n, mk)
            for i in range(mk):
                for j in range(i, mk):
                    v = 0.5 * ((DD[k, i, j] + Hc[i, j]) + (DD[k, j, i] + Hc[j, i]))
                    H[k, i, j] = v
                    H[k, j, i] = v
            _mm_tn(Ak, XB, G, n, n, mk)  # A'X B
            for i in range(n):
                for q in range(mk):
                    G[i, q] += DC[k, q, i]  # + C'D = (D'C)'
            for i in range(mk):
                for j in range(mk):
                    Hc[i, j] = H[k, i, j]
                for j in range(n):
                    Ft[i, j] = G[j, i]
            if not _lu_solve(Hc, Ft, mk, n):
                return 1 + k
            for i in range(mk):
                for j in range(n):
                    F[k, i, j] = -Ft[i, j]
            for i in range(n):  # G H^{-1} G' = G Ft
                for q in range(mk):
                    g = G[i, q]
                    for j in range(n):
                        GHG[i, j] += g * Ft[q, j]
            for i in range(n):
                for q in range(mk):
                    b = Bk[i, q]
                    for j in range(n):
                        Acl[k, i, j] -= b * Ft[q, j]
        for i in range(n):
            for j in range(i, n):
                g = 0.5 * (GHG[i, j] + GHG[j, i])
                GHG[i, j] = g
                GHG[j, i] = g
        for i in range(n):
            for j in range(n):
                R[k, i, j] = AXA[i, j] + CC[k, i, j] - GHG[i, j] - X[k, i, j]
        for i in range(n):
            for j in range(i + 1, n):
                v = 0.5 * (R[k, i, j] + R[k, j, i])
                R[k, i, j] = v
                R[k, j, i] = v
        scale = _fro(X[k], n) + _fro(AXA, n) + _fro(CC[k], n) + _fro(GHG, n)
        res[k] = _fro(R[k], n) / scale if scale > 0.0 else 0.0
    return 0


@jit
def monodromy(Acl, Phi):
    """Phi = Acl[h-1] ... Acl[1] Acl[0], the one-period transition matrix of the closed loop."""
    h, n = Acl.shape[0], Acl.shape[1]
    T = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            Phi[i, j] = 1.0 if i == j else 0.0
    for k in range(h):
        _mm(Acl[k], Phi, T, n, n, n)
        for i in range(n):
            for j in range(n):
                Phi[i, j] = T[i, j]


@jit
def condense(A, B, C, D, m, p, rep, At, Bt, Ht) -> int:
    """Each tick's Riccati map as X -> Ht + At' X (I + Bt Bt' X)^{-1} At (core.periodic.riccati._condense).

    With the Householder QR D = Q R (R1 its leading m x m block, nonsingular) and Y = Q'C
    (Y1 its first m rows, Y2 the rest): At = A - B R1^{-1} Y1, Bt = B R1^{-1} and
    Ht = Y2'Y2 = C'(I - D (D'D)^{-1} D')C, a Gram matrix, so positive semidefinite as formed.
    Computed at the ticks k with rep[k] == k and copied to the others (rep[k] < k: the same data).
    Returns 0, or 1 + k when R1 has a zero diagonal entry at tick k.
    """
    h, n = A.shape[0], A.shape[1]
    mmax, pmax = B.shape[2], C.shape[1]
    Dq = np.empty((pmax, mmax))
    Y = np.empty((pmax, n))
    v = np.empty(pmax)
    BR = np.empty((n, mmax))
    for k in range(h):
        r = rep[k]
        if r != k:
            for i in range(n):
                for j in range(n):
                    At[k, i, j] = At[r, i, j]
                    Ht[k, i, j] = Ht[r, i, j]
                for j in range(mmax):
                    Bt[k, i, j] = Bt[r, i, j]
            continue
        mk, pk = m[k], p[k]
        for i in range(pk):
            for j in range(mk):
                Dq[i, j] = D[k, i, j]
            for j in range(n):
                Y[i, j] = C[k, i, j]
        for c in range(mk):  # Householder reflector of column c, applied to D's later columns and to Y
            s = 0.0
            for i in range(c, pk):
                s += Dq[i, c] * Dq[i, c]
            alpha = np.sqrt(s)
            if alpha == 0.0:
                return 1 + k
            if Dq[c, c] > 0.0:
                alpha = -alpha
            for i in range(c, pk):
                v[i] = Dq[i, c]
            v[c] -= alpha
            vv = 0.0
            for i in range(c, pk):
                vv += v[i] * v[i]
            Dq[c, c] = alpha
            for i in range(c + 1, pk):
                Dq[i, c] = 0.0
            if vv == 0.0:
                continue
            for j in range(c + 1, mk):
                t = 0.0
                for i in range(c, pk):
                    t += v[i] * Dq[i, j]
                t *= 2.0 / vv
                for i in range(c, pk):
                    Dq[i, j] -= t * v[i]
            for j in range(n):
                t = 0.0
                for i in range(c, pk):
                    t += v[i] * Y[i, j]
                t *= 2.0 / vv
                for i in range(c, pk):
                    Y[i, j] -= t * v[i]
        # BR = B R1^{-1}: rows solved against the upper triangle, column by column
        for i in range(n):
            for j in range(mk):
                t = B[k, i, j]
                for q in range(j):
                    t -= BR[i, q] * Dq[q, j]
                BR[i, j] = t / Dq[j, j]
        for i in range(n):
            for j in range(n):
                At[k, i, j] = A[k, i, j]
                Ht[k, i, j] = 0.0
            for j in range(mmax):
                Bt[k, i, j] = BR[i, j] if j < mk else 0.0
            for q in range(mk):
                b = BR[i, q]
                for j in range(n):
                    At[k, i, j] -= b * Y[q, j]
        for q in range(mk, pk):
            for i in range(n):
                y = Y[q, i]
                for j in range(n):
                    Ht[k, i, j] += y * Y[q, j]
    return 0
