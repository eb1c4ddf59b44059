#!/usr/bin/env python3
"""The back-model fit of horseback (MODEL.md §5, §7) in numpy/scipy, for timing against
`cargo bench --bench fit`.

Same model (exact first-order-hold periodic steady state of b·dx/dt + k·x = f, half-stride
delay, |·| pattern terms, offset terms), same log parameters and bounds, same data and the
same 16 starting points: the Rust bench writes them to target/fit-bench-data.json.
The fit is scipy.optimize.least_squares (method "trf", the bounded one) from every start,
keeping the lowest SSE. The Jacobian is analytic (the derivative recurrence, as in Rust)
unless --jac 2-point is given.

Install (a venv, not system-wide):
    python3 -m venv /tmp/hb-venv
    /tmp/hb-venv/bin/pip install -r scripts/requirements-bench.txt
Run (after `cargo bench --bench fit` has written the data):
    /tmp/hb-venv/bin/python scripts/fit_scipy.py [--data target/fit-bench-data.json]
        [--repeats 20] [--jac analytic|2-point]
"""

import argparse
import json
import math
import statistics
import sys
import time

try:
    import numpy as np
    from scipy.optimize import least_squares
    from scipy.signal import lfilter
except ImportError:  # pragma: no cover
    sys.exit(
        "needs numpy and scipy: python3 -m venv /tmp/hb-venv && "
        "/tmp/hb-venv/bin/pip install -r scripts/requirements-bench.txt"
    )

NAMES = ["ks1", "bs1", "kh1", "bh1", "ks2", "bs2", "kh2", "bh2"]


def half_stride_delay(left):
    n = len(left)
    if n % 2 == 0:
        return np.roll(left, n // 2)
    return 0.5 * (np.roll(left, (n - 1) // 2) + np.roll(left, (n + 1) // 2))


_M = np.arange(2, 22, dtype=float)
# (−1)^m / m! for the series of the weights at small z.
_SERIES = np.array([(-1.0) ** m / math.factorial(int(m)) for m in _M])


def weights(z):
    """e, p0, p1, q0 of the FOH recurrence X[n+1] = e X[n] + p0 f[n] + p1 f[n+1], x = X/k."""
    e = math.exp(-z)
    if z < 1.0:
        term = _SERIES * z ** (_M - 1.0)
        p1 = term.sum()
        p0 = ((_M - 1.0) * term).sum()
        q0 = ((_M - 1.0) ** 2 * term).sum()
    else:
        p0 = (-math.expm1(-z) - z * e) / z
        p1 = (math.expm1(-z) + z) / z
        q0 = z * e - p0
    return e, p0, p1, q0


def periodic(e, g):
    """x[n+1] = e x[n] + g[n], x[N] = x[0]: closed-form start, then a linear filter."""
    n = len(g)
    s = np.dot(e ** np.arange(n - 1, -1, -1, dtype=float), g)
    x0 = s / -math.expm1(math.log(e) * n) if e > 0 else s
    y, _ = lfilter([1.0], [1.0, -e], g, zi=[e * x0])
    return np.concatenate(([x0], y[:-1]))


def spring_damper(f, k, b, fs, with_derivative):
    """x, and (dx/d ln k, dx/d ln b) if asked."""
    z = k / (b * fs)
    e, p0, p1, q0 = weights(z)
    f_next = np.roll(f, -1)
    big_x = periodic(e, p0 * f + p1 * f_next)
    if not with_derivative:
        return big_x / k, None, None
    d = periodic(e, q0 * f + p0 * f_next - z * e * big_x)
    return big_x / k, (d - big_x) / k, -d / k


class Model:
    def __init__(self, f1, f2, fs):
        f1r, f2r = half_stride_delay(f1), half_stride_delay(f2)
        self.inputs = [f1 - f1r, f2 - f2r, f1 + f1r, f2 + f2r]
        self.fs = fs

    def back(self, theta, with_derivative=False):
        p = np.exp(theta)
        sol = [
            spring_damper(self.inputs[s], p[2 * s], p[2 * s + 1], self.fs, with_derivative)
            for s in range(4)
        ]
        (u1, a1, b1), (u2, a2, b2), (o1, a3, b3), (o2, a4, b4) = sol
        xf, xh = np.abs(u1), np.abs(u2)
        back = o1 + o2 + np.abs(xf - xh)
        if not with_derivative:
            return back, None
        sign = lambda v: np.where(v < 0.0, -1.0, 1.0)
        sigma = sign(xf - xh)
        sf, sh = sigma * sign(u1), -sigma * sign(u2)
        jac = np.column_stack([sf * a1, sf * b1, sh * a2, sh * b2, a3, b3, a4, b4])
        return back, jac


def fit(model, measured, lo, hi, starts, jac_kind):
    best = None
    for start in starts:
        x0 = np.clip(np.log(start), lo, hi)
        if jac_kind == "analytic":
            jac = lambda t: model.back(t, True)[1]
        else:
            jac = "2-point"
        res = least_squares(
            lambda t: model.back(t)[0] - measured, x0, jac=jac, bounds=(lo, hi), method="trf"
        )
        sse = float(np.dot(res.fun, res.fun))
        if best is None or sse < best[0]:
            best = (sse, res.x, res.nfev)
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", default="target/fit-bench-data.json")
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--jac", choices=["analytic", "2-point"], default="analytic")
    args = ap.parse_args()
    with open(args.data) as fh:
        d = json.load(fh)
    fs = float(d["fs_hz"])
    f1 = np.array(d["shoulder_jrf_n"], float)
    f2 = np.array(d["hip_jrf_n"], float)
    measured = np.array(d["measured_back_force_n"], float)
    lo = np.log([d["bounds"]["lower"][k] for k in NAMES])
    hi = np.log([d["bounds"]["upper"][k] for k in NAMES])
    starts = [np.array([s[k] for k in NAMES]) for s in d["starts"]]
    model = Model(f1, f2, fs)

    # Check the model against the Rust one at the Rust optimum.
    rust = d["rust_fit"]
    theta_rust = np.log([rust["coefficients"][k] for k in NAMES])
    r = model.back(theta_rust)[0] - measured
    print(f"model check: SSE at the Rust optimum {np.dot(r, r):.6f} N² (Rust {rust['sse_n2']:.6f})")

    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        sse, theta, _ = fit(model, measured, lo, hi, starts, args.jac)
        times.append(time.perf_counter() - t0)
    coef = dict(zip(NAMES, np.exp(theta)))
    print(f"scipy least_squares (trf, jac={args.jac}), {len(starts)} starts, {len(measured)} samples")
    print(f"  best SSE {sse:.6f} N² (Rust {rust['sse_n2']:.6f})")
    print("  coefficients " + ", ".join(f"{k}={v:.4g}" for k, v in coef.items()))
    print(
        f"  time per fit over {args.repeats} repeats: median {statistics.median(times) * 1e3:.1f} ms, "
        f"min {min(times) * 1e3:.1f} ms"
    )


if __name__ == "__main__":
    main()
