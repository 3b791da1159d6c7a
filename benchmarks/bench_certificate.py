"""Benchmark: the common Lyapunov certificate of the helicopter's scheduled family.

The family is `mrtrack check --certify`'s: the frozen closed loops of the
paper-ramp design on its 11 grid points and their 10 midpoints (21 loops of
56 states, h = 20). core.periodic.common_lyapunov.common_certificate bisects the
per-tick rate to 1e-4; each feasibility problem is listed with its outcome,
Newton steps and time. One Newton step is timed by its two parts (the
assembly of the Hessian, one matrix product per block, and its Cholesky
factorization). ``--clarabel S`` also runs the same lifted feasibility
problem at one rate through cvxpy + Clarabel, in a child process stopped
after S seconds, and reports how far it got and its peak memory.

``--blocks 20 --no-bisect``: one Lyapunov matrix per tick, the first
certificate found at rho = 1 (what `mrtrack check --per-tick` computes).
Every certificate found is re-checked with scipy's generalized eigenvalues.

Usage: python3 benchmarks/bench_certificate.py [--blocks J] [--tol T] [--no-bisect] [--clarabel S] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import platform
import resource
import time

import numpy as np


def _loops():
    from core.flight.mission import load_mission
    from core.rotorcraft.design import design_for, frozen_closed_loops

    design = design_for(load_mission("paper-ramp"), "multi")
    g = design.alphas
    alphas = np.sort(np.concatenate([g, 0.5 * (g[1:] + g[:-1])]))
    return frozen_closed_loops(design, alphas)


def _newton_parts(M, s):
    """Seconds of one Hessian assembly and of one Newton solve (factorization included) at the start point."""
    from core.periodic import common_lyapunov as cl

    N, J, n, _ = M.shape
    T, Ti = cl._coordinates(M)
    Mt = Ti[np.r_[1:J, 0]][None] @ M @ T[None]
    X = np.broadcast_to(2.0 * np.eye(n), (J, n, n)).copy()
    t = float(np.linalg.eigvalsh(cl._cones(Mt, X, 1.0, 0.0))[:, :, 0].min()) - 1.0
    W = np.linalg.inv(cl._cones(Mt, X, 1.0, t))
    idx = cl._svec_index(n)
    t0 = time.perf_counter()
    D, E, col, htt, g = cl._newton_blocks(Mt, W, np.linalg.inv(X - np.eye(n)),
                                          np.linalg.inv(cl.KAPPA * np.eye(n) - X), 1.0, 1.0, idx)
    t1 = time.perf_counter()
    cl._newton_step(D, E, col, htt, -g)
    return t1 - t0, time.perf_counter() - t1, g.size


def _rate_by_scipy(loops, P) -> float:
    """Independent check of a certificate: scipy's generalized eigenvalues, tick by tick or per block."""
    import scipy.linalg as sla

    J, h = P.shape[0], loops[0].h
    s = h // J
    worst = 0.0
    for lp in loops:
        for j in range(J):
            M = np.eye(lp.n)
            for k in range(j * s, (j + 1) * s):
                M = lp.A[k] @ M
            worst = max(worst, sla.eigh(M.T @ P[(j + 1) % J] @ M, P[j], eigvals_only=True)[-1])
    return float(worst ** (0.5 / s))


#: The child's address-space limit, so that running out of memory is a MemoryError there, not the OOM killer.
CHILD_MEMORY_BYTES = 20 * 2**30


def _clarabel_child(q, rho):
    import cvxpy as cp

    from core.periodic import common_lyapunov as cl

    resource.setrlimit(resource.RLIMIT_AS, (CHILD_MEMORY_BYTES, CHILD_MEMORY_BYTES))
    t0 = time.perf_counter()
    loops = _loops()
    M = cl.block_transitions(np.stack([lp.A for lp in loops]), 1)
    n, h = loops[0].n, loops[0].h
    X = cp.Variable((n, n), symmetric=True)
    c = rho ** (2 * h)
    cons = [X >> np.eye(n)] + [c * X - m.T @ X @ m >> 0 for m in M[:, 0]]
    prob = cp.Problem(cp.Minimize(0), cons)
    q.put(("built", time.perf_counter() - t0))
    try:
        prob.solve(solver=cp.CLARABEL)
    except MemoryError:
        q.put(("MemoryError", time.perf_counter() - t0, f"address space limited to {CHILD_MEMORY_BYTES / 2**30:.0f} GiB"))
        return
    q.put(("solved", time.perf_counter() - t0, prob.status))


def _clarabel(seconds: float, rho: float) -> dict:
    """Run the Clarabel child for at most ``seconds``; its outcome and the peak memory of children."""
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    p = ctx.Process(target=_clarabel_child, args=(q, rho))
    t0 = time.perf_counter()
    p.start()
    p.join(seconds)
    finished = not p.is_alive()
    if not finished:
        p.kill()
        p.join()
    msgs = []
    while not q.empty():
        msgs.append(q.get())
    peak_gb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1e6
    solved = [m for m in msgs if m[0] == "solved"]
    if solved:
        outcome = f"status {solved[0][2]} after {solved[0][1]:.0f} s"
    elif finished:
        outcome = f"died with exit code {p.exitcode} (Clarabel aborts when an allocation fails)"
    else:
        outcome = f"stopped after {seconds:.0f} s"
    return {"rho": rho, "limit_s": seconds, "outcome": outcome, "wall_s": time.perf_counter() - t0,
            "messages": [list(m) for m in msgs], "peak_rss_gb": peak_gb,
            "address_space_limit_gb": CHILD_MEMORY_BYTES / 2**30}


def main() -> None:
    from core.periodic import common_lyapunov as cl

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--blocks", type=int, default=1, help="Lyapunov matrices per period (1: lifted)")
    ap.add_argument("--tol", type=float, default=1e-4)
    ap.add_argument("--no-bisect", action="store_true", help="stop at the first certificate (at rho = 1)")
    ap.add_argument("--clarabel", type=float, default=0.0, help="also run Clarabel at one rate for at most S seconds")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()

    loops = _loops()
    A = np.stack([lp.A for lp in loops])
    h = loops[0].h
    asm_s, chol_s, unknowns = _newton_parts(cl.block_transitions(A, args.blocks), h // args.blocks)
    t0 = time.perf_counter()
    cert = cl.common_certificate(loops, blocks=args.blocks, tol=args.tol, bisect=not args.no_bisect)
    total = time.perf_counter() - t0
    rho_scipy = _rate_by_scipy(loops, cert.P) if cert.found else None
    res = {
        "systems": len(loops), "states": loops[0].n, "h": h, "blocks": args.blocks, "tol": args.tol,
        "newton_unknowns": unknowns, "assembly_s": asm_s, "newton_solve_s": chol_s, "bisect": not args.no_bisect,
        "rho_rechecked_by_scipy": rho_scipy,
        "total_s": total, "found": cert.found, "rho": cert.rho, "rate": cert.rate, "margin": cert.margin,
        "excluded_below": cert.excluded_below, "lower_bound": cert.lower_bound, "kappa": cert.kappa,
        "solves": [{"rho": r.target, "solvable": r.solvable, "rho_proved": r.rho, "bound": r.bound,
                    "newton_steps": r.newton_steps,
                    "seconds": r.seconds} for r in cert.solves],
        "peak_rss_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6,
        "message": cert.message,
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}",
    }
    print(f"{res['systems']} loops of {res['states']} states, h = {h}, {args.blocks} block(s): "
          f"Newton system {unknowns} unknowns, assembly {asm_s * 1e3:.0f} ms, factorization and solve {chol_s * 1e3:.0f} ms")
    for r in res["solves"]:
        if r["solvable"]:
            what = f"rho {r['rho_proved']:.6f} proven by the X found"
        elif r["solvable"] is False:
            what = f"none exists: multipliers bound t by {r['bound']:.3g}"
        else:
            what = "undecided"
        print(f"  rho {r['rho']:.6f}: {what}; {r['newton_steps']} Newton steps, {r['seconds']:.1f} s")
    print(f"total {total:.1f} s, peak memory {res['peak_rss_gb']:.2f} GB")
    print(cert.message)
    if cert.found:
        print(f"the certificate re-checked with scipy's generalized eigenvalues: per-tick rho {rho_scipy:.9f}")
    if args.clarabel > 0:
        rho = cert.rho if cert.found else 1.0 - 1e-9
        res["clarabel"] = _clarabel(args.clarabel, float(rho))
        c = res["clarabel"]
        print(f"cvxpy + Clarabel, the same lifted problem at rho = {rho:.6f}: {c['outcome']}, "
              f"wall {c['wall_s']:.0f} s, peak memory {c['peak_rss_gb']:.2f} GB "
              f"(address space limited to {c['address_space_limit_gb']:.0f} GiB)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f, indent=2)


if __name__ == "__main__":
    main()
