#!/usr/bin/env python3
"""The cloud profile family of docs/design.md section 2.3.8 in its two moment equations alone,
against a resolved settling-diffusion solve: the figures of design.md 2.3.8 ("How the tail came to
be", "Limit: the family's history") and docs/results.md section 7.

A slurry released at rest in a gap (gap units: height 1, settling speed 1, time in gap fall times
G / w_s) settles and mixes with the inverse Peclet number lambda = eps / (w_s G); grains leave
through the bed at w_s c_b, none through the top. In plug flow this is the ROM's problem with
t = x / U, and the deposit rate w_s c_b(t) is its deposit profile.

- Reference: c(z, t) on 1000 cells, settling as an exact shift of one cell per step, diffusion
  implicit (zero diffusive flux at both walls).
- Moment model: m = int c dz and n = int c z dz with dm/dt = -c_b and dn/dt = -m + lambda (c_b -
  c_top) (the exact moment equations), c_b and c_top from the family at zeta = n / m, RK4.
  Three tails: "old" l^2 = lambda^2 + lambda a (1 - a), "intermediate" lambda^2 + 2 lambda a (1 - a),
  "current" lambda^2 + 2 lambda (1 - a) a / (a + l_e) (propdune's since 2026-12-24).

Printed: the L2 error of the deposit rate over two fall times, per tail and Peclet number, for a
release over the whole gap (the ROM's inflow) and over its lower half and quarter (outside the
family). Python 3 standard library only; about a minute.

Usage: python3 validation/suspension/moment_check.py
"""
import bisect
import math


def moments(a, l):
    """Mass, first moment and top value of c = 1 (s <= a), exp(-(s - a) / l) above, on [0, 1]."""
    b = 1.0 - a
    if l <= 0:
        return a, 0.5 * a * a, 0.0
    one_minus_top = -math.expm1(-b / l)
    top = 1.0 - one_minus_top
    mass = a + l * one_minus_top
    first = 0.5 * a * a + a * l * one_minus_top + l * l * one_minus_top - l * b * top
    return mass, first, top


def tail(form, a, lam):
    if form == "old":
        return math.sqrt(lam * lam + lam * a * (1 - a))
    if form == "intermediate":
        return math.sqrt(lam * lam + 2 * lam * a * (1 - a))
    edge = 2 * lam * (1 - a)
    l_edge = edge / (lam + math.sqrt(lam * lam + edge))
    g = a / (a + l_edge) if a + l_edge > 0 else 0.0
    return math.sqrt(lam * lam + edge * g)


def bisect_increasing(f, target, lo, hi, iterations=80):
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if f(mid) < target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def profile(form, zeta, lam):
    """(c_b / c_mean, c_top / c_mean) of the family at mean height zeta."""
    if zeta >= 0.5:
        z = min(zeta, 1.0)
        return 2 - 2 * z, 2 * z
    zeta = max(zeta, 1e-4)

    def centroid(a):
        m = moments(a, tail(form, a, lam))
        return m[1] / m[0]

    def exp_centroid(l):
        m = moments(0.0, l)
        return m[1] / m[0]

    if centroid(0.0) < zeta:
        a = bisect_increasing(centroid, zeta, 0.0, 1.0)
        l = tail(form, a, lam)
    else:
        a, l = 0.0, bisect_increasing(exp_centroid, zeta, 1e-12, lam)
    m = moments(a, l)
    return 1.0 / m[0], m[2] / m[0]


def reference(lam, release, cells=1000, t_end=2.0):
    """Deposit rate c_b(t) of the resolved solve, at t = k dz."""
    dz = 1.0 / cells
    r = lam / dz  # lambda dt / dz^2 with dt = dz
    c = [1.0 if (i + 0.5) * dz < release else 0.0 for i in range(cells)]
    lower = [-r if i > 0 else 0.0 for i in range(cells)]
    upper = [-r if i < cells - 1 else 0.0 for i in range(cells)]
    diag = [1 + (r if i > 0 else 0.0) + (r if i < cells - 1 else 0.0) for i in range(cells)]
    cp, dp = [0.0] * cells, [0.0] * cells
    out, k = [], 0
    while k * dz <= t_end * (1 + 1e-12):
        out.append((k * dz, c[0]))
        c = c[1:] + [0.0]  # settling: one cell down per step; the lowest cell's grains deposit
        cp[0] = upper[0] / diag[0]
        dp[0] = c[0] / diag[0]
        for i in range(1, cells):  # Thomas algorithm
            den = diag[i] - lower[i] * cp[i - 1]
            cp[i] = upper[i] / den
            dp[i] = (c[i] - lower[i] * dp[i - 1]) / den
        c[cells - 1] = dp[cells - 1]
        for i in range(cells - 2, -1, -1):
            c[i] = dp[i] - cp[i] * c[i + 1]
        k += 1
    return out


def moment_model(form, lam, release, steps=2000, t_end=2.0):
    h = t_end / steps

    def rates(m, n):
        bed, top = profile(form, n / m, lam)
        return -bed * m, -m + lam * m * (bed - top)

    m, n = release, 0.5 * release * release
    out = [(0.0, profile(form, n / m, lam)[0] * m)]
    for i in range(steps):
        k1 = rates(m, n)
        k2 = rates(m + 0.5 * h * k1[0], n + 0.5 * h * k1[1])
        k3 = rates(m + 0.5 * h * k2[0], n + 0.5 * h * k2[1])
        k4 = rates(m + h * k3[0], n + h * k3[1])
        m += h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        n += h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        out.append(((i + 1) * h, profile(form, n / m, lam)[0] * m))
    return out


def interpolate(series, t):
    ts = [p[0] for p in series]
    j = min(max(bisect.bisect_right(ts, t), 1), len(ts) - 1)
    (t0, y0), (t1, y1) = series[j - 1], series[j]
    return y0 + (t - t0) / (t1 - t0) * (y1 - y0)


def l2_error(model, ref, t_end, samples=400):
    num = den = 0.0
    for i in range(samples):
        t = (i + 0.5) * t_end / samples
        a, b = interpolate(model, t), interpolate(ref, t)
        num += (a - b) ** 2
        den += b * b
    return math.sqrt(num / den)


def main():
    forms = ("old", "intermediate", "current")
    for release in (1.0, 0.5, 0.25):
        t_end = 2.0 * release
        print(f"release over {release:g} of the gap (deposit L2 over {t_end:g} fall times)")
        print("  Pe     " + "".join(f"{f:>14}" for f in forms))
        for pe in (2, 6, 20, 100):
            ref = reference(1.0 / pe, release, t_end=t_end)
            errs = [l2_error(moment_model(f, 1.0 / pe, release, t_end=t_end), ref, t_end) for f in forms]
            print(f"  {pe:<7}" + "".join(f"{100 * e:13.2f}%" for e in errs), flush=True)


if __name__ == "__main__":
    main()
