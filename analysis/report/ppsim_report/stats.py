"""Statistics helpers of the study report (numpy only; no scipy).

Conventions match the study file's /statistics (docs/output.md): NaN entries are left out, std divides
by n - 1, quantiles interpolate linearly between order statistics (numpy's default, Hyndman-Fan 7).
"""
import math

import numpy as np

# The 2-D "k sigma" ellipses of the landing scatter: the Mahalanobis radius k bounds the probability
# p(k) = 1 - exp(-k^2 / 2) of a bivariate normal (chi-square with 2 degrees of freedom).
SIGMA_PROBABILITIES = (0.3935, 0.8647, 0.9889)


def finite(x):
    """The finite entries of a 1-D array."""
    x = np.asarray(x, dtype=float)
    return x[np.isfinite(x)]


def rankdata(a):
    """Ranks 1..n of a 1-D array, ties given their average rank (as scipy.stats.rankdata 'average')."""
    a = np.asarray(a, dtype=float)
    n = a.size
    if n == 0:
        return np.zeros(0)
    sorter = np.argsort(a, kind="mergesort")
    inv = np.empty(n, dtype=np.intp)
    inv[sorter] = np.arange(n, dtype=np.intp)
    s = a[sorter]
    obs = np.r_[True, s[1:] != s[:-1]]
    dense = np.cumsum(obs)[inv]
    count = np.r_[np.flatnonzero(obs), n]
    return 0.5 * (count[dense] + count[dense - 1] + 1)


def pearson(x, y):
    """Pearson correlation of two equal-length 1-D arrays; NaN when either is constant or n < 3."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.size < 3:
        return math.nan
    dx = x - x.mean()
    dy = y - y.mean()
    sx = math.sqrt(float(dx @ dx))
    sy = math.sqrt(float(dy @ dy))
    scale_x = max(1.0, float(np.abs(x).max()))
    scale_y = max(1.0, float(np.abs(y).max()))
    if sx <= 1e-12 * scale_x * math.sqrt(x.size) or sy <= 1e-12 * scale_y * math.sqrt(y.size):
        return math.nan
    return float(np.clip((dx @ dy) / (sx * sy), -1.0, 1.0))


def spearman(x, y):
    """Spearman's rank correlation: the Pearson correlation of the (average) ranks."""
    return pearson(rankdata(x), rankdata(y))


def prcc(X, y):
    """Partial rank correlation coefficient of each column of X (n, P) with y (n,).

    Every column and y are rank-transformed; for input j the ranks of x_j and of y are each regressed
    (least squares, with an intercept) on the ranks of the other P - 1 inputs, and the residuals are
    correlated (Pearson). NaN where that is undefined: a constant input, too few runs (n < P + 3), or
    nothing left of y or x_j once the others are regressed out.
    """
    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float)
    n, P = X.shape
    out = np.full(P, math.nan)
    if n < P + 3:
        return out
    R = np.column_stack([rankdata(X[:, j]) for j in range(P)]) if P else np.zeros((n, 0))
    ry = rankdata(y)
    ones = np.ones((n, 1))
    for j in range(P):
        A = np.hstack([ones, np.delete(R, j, axis=1)])
        coef_x, *_ = np.linalg.lstsq(A, R[:, j], rcond=None)
        coef_y, *_ = np.linalg.lstsq(A, ry, rcond=None)
        rx = R[:, j] - A @ coef_x
        res_y = ry - A @ coef_y
        # Residuals at round-off level mean x_j (or y) is a function of the others: undefined.
        if np.std(rx) < 1e-9 * n or np.std(res_y) < 1e-9 * n:
            continue
        out[j] = pearson(rx, res_y)
    return out


def correlation_critical(n, controlled=0, alpha_z=1.959964):
    """|r| below which a (partial) correlation of n samples with `controlled` variables held is not
    distinguishable from 0 at the 5 % level (Fisher z: atanh(r) ~ N(0, 1 / (n - 3 - controlled)))."""
    dof = n - 3 - controlled
    if dof <= 0:
        return math.nan
    return math.tanh(alpha_z / math.sqrt(dof))


def sigma_radius(p):
    """Mahalanobis radius of the ellipse holding probability p of a bivariate normal:
    sqrt(-2 ln(1 - p)) (the chi-square quantile with 2 degrees of freedom, square-rooted)."""
    return math.sqrt(-2.0 * math.log(1.0 - p))


def covariance_ellipse(points, radius, samples=200):
    """The ellipse {x : (x - m)^T C^-1 (x - m) = radius^2} of 2-D points (n, 2), as (samples, 2)
    coordinates, with m the mean and C the sample covariance (divides by n - 1). None if n < 3 or C is
    singular."""
    pts = np.asarray(points, dtype=float)
    if pts.shape[0] < 3:
        return None
    m = pts.mean(axis=0)
    C = np.cov(pts.T, ddof=1)
    w, V = np.linalg.eigh(C)
    if not np.all(np.isfinite(w)) or w.min() <= 1e-12 * max(w.max(), 1e-300):
        return None
    a = np.linspace(0.0, 2.0 * math.pi, samples)
    circle = np.vstack([np.cos(a), np.sin(a)])  # (2, samples)
    return (m[:, None] + radius * V @ (np.sqrt(w)[:, None] * circle)).T


def mahalanobis(points, centre, cov):
    """Mahalanobis distances of points (n, 2) from centre under covariance cov."""
    d = np.asarray(points, dtype=float) - np.asarray(centre, dtype=float)
    Ci = np.linalg.inv(cov)
    return np.sqrt(np.einsum("ni,ij,nj->n", d, Ci, d))


def se_std(x):
    """Standard error of the sample standard deviation from the fourth moment, without assuming
    normality (docs/output.md): sqrt((m4 - s^4 (n - 3) / (n - 1)) / n) / (2 s). NaN if undefined."""
    x = finite(x)
    n = x.size
    if n < 4:
        return math.nan
    s = float(np.std(x, ddof=1))
    if s <= 0:
        return math.nan
    m4 = float(np.mean((x - x.mean()) ** 4))
    v = (m4 - s**4 * (n - 3) / (n - 1)) / n
    return math.sqrt(v) / (2.0 * s) if v > 0 else math.nan


def summary(x, levels):
    """n, mean, std, min, max, se_mean, se_std and quantiles at `levels` of the finite entries of x."""
    x = finite(x)
    n = x.size
    out = {"n": n, "mean": math.nan, "std": math.nan, "min": math.nan, "max": math.nan, "se_mean": math.nan,
           "se_std": math.nan, "quantiles": np.full(len(levels), math.nan)}
    if n == 0:
        return out
    out["mean"] = float(x.mean())
    out["min"] = float(x.min())
    out["max"] = float(x.max())
    out["quantiles"] = np.quantile(x, levels)
    if n >= 2:
        out["std"] = float(np.std(x, ddof=1))
        out["se_mean"] = out["std"] / math.sqrt(n)
        out["se_std"] = se_std(x)
    return out


def running_moments(x):
    """Running mean, std (n - 1) and their standard errors over the first n = 1..N entries of x (its
    finite entries, in order). Returns (n, mean, std, se_mean, se_std), each of length N."""
    x = finite(x)
    N = x.size
    n = np.arange(1, N + 1, dtype=float)
    mean = np.full(N, math.nan)
    std = np.full(N, math.nan)
    sem = np.full(N, math.nan)
    ses = np.full(N, math.nan)
    if N == 0:
        return n, mean, std, sem, ses
    shift = x.mean()  # central sums about a fixed point, for round-off
    d = x - shift
    s1 = np.cumsum(d)
    s2 = np.cumsum(d**2)
    s3 = np.cumsum(d**3)
    s4 = np.cumsum(d**4)
    mu = s1 / n  # running mean of d
    mean = shift + mu
    with np.errstate(invalid="ignore", divide="ignore"):
        m2 = s2 / n - mu**2  # biased central moments of the first n
        m2 = np.maximum(m2, 0.0)
        m4 = s4 / n - 4 * mu * s3 / n + 6 * mu**2 * s2 / n - 3 * mu**4
        var = np.where(n >= 2, m2 * n / np.maximum(n - 1, 1), math.nan)
        std = np.sqrt(var)
        sem = np.where(n >= 2, std / np.sqrt(n), math.nan)
        v = (m4 - var**2 * (n - 3) / np.maximum(n - 1, 1)) / n
        ses = np.where((n >= 4) & (v > 0) & (std > 0), np.sqrt(np.maximum(v, 0.0)) / (2 * std), math.nan)
    return n, mean, std, sem, ses


def percentile_rank(values, x):
    """The percentile rank [%] of x among the finite values: 100 (#(v < x) + #(v == x) / 2) / n."""
    v = finite(values)
    if v.size == 0 or not math.isfinite(x):
        return math.nan
    return 100.0 * (np.count_nonzero(v < x) + 0.5 * np.count_nonzero(v == x)) / v.size


def envelope(samples, levels):
    """Per column (time) of samples (K runs, T): n, mean, std (n - 1) and quantiles (T, L), NaN left out."""
    S = np.asarray(samples, dtype=float)
    K, T = S.shape
    ok = np.isfinite(S)
    n = ok.sum(axis=0)
    mean = np.full(T, math.nan)
    std = np.full(T, math.nan)
    q = np.full((T, len(levels)), math.nan)
    has = n > 0
    if has.any():
        Z = np.where(ok, S, 0.0)
        mean[has] = Z[:, has].sum(axis=0) / n[has]
        two = n >= 2
        dev = np.where(ok, S - mean, 0.0)
        std[two] = np.sqrt((dev[:, two] ** 2).sum(axis=0) / (n[two] - 1))
        for i in np.flatnonzero(has):
            q[i] = np.quantile(S[ok[:, i], i], levels)
    return n, mean, std, q


def unwrap_angle(x, period=2.0 * math.pi):
    """An angle history [rad] with its jumps of a period removed (numpy's unwrap), restarted after NaN gaps."""
    x = np.array(x, dtype=float)
    out = np.full_like(x, math.nan)
    ok = np.isfinite(x)
    i = 0
    while i < x.size:
        if not ok[i]:
            i += 1
            continue
        j = i
        while j < x.size and ok[j]:
            j += 1
        out[i:j] = np.unwrap(x[i:j], period=period)
        i = j
    return out


def attitude_for_envelope(att):
    """The attitude (roll, pitch, yaw) [rad] (T, 3) of one run as the cargo-attitude figure uses it: roll and
    pitch as in the file; yaw followed continuously with its jumps of pi removed. A cargo that keeps turning
    under its canopies goes past 180 deg instead of jumping by 360; where the body's X axis passes the
    vertical (pitch +-90 deg) the file's yaw jumps by 180 deg (the nose now points the other way), and the
    yaw here is continued through it: the heading of the X axis as a line, not as a direction. Assumes the
    yaw changes by less than 90 deg between samples away from the vertical."""
    a = np.array(att, dtype=float)
    a[:, 2] = unwrap_angle(a[:, 2], period=math.pi)
    return a
