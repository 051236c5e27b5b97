"""The report's figures. Each make_* function draws one PNG and returns its caption, or raises Skip."""
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import layout as L  # noqa: E402
from . import stats  # noqa: E402
from .errors import BadInput, Skip  # noqa: E402

DPI = 100
MAX_PANELS = 36
MARKERS = ["o", "s", "^", "D", "v", "P", "X", "*", "<", ">"]
TEST_COLOURS = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"]

plt.rcParams.update({"font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9, "legend.fontsize": 8,
                     "xtick.labelsize": 8, "ytick.labelsize": 8, "axes.grid": True, "grid.alpha": 0.3})


def save(fig, outdir, name):
    """Write the PNG under a temporary name, then rename it into place."""
    path = os.path.join(outdir, name)
    tmp = path + ".tmp"
    fig.savefig(tmp, format="png", dpi=DPI)
    plt.close(fig)
    os.replace(tmp, path)
    return name


def grid(n, ncols, w, h, left=0.7, right=0.2, top=0.35, bottom=0.5, hspace=0.7, wspace=0.7):
    """n axes of w x h inches in rows of ncols, with margins and gaps in inches (no tight_layout: it costs a
    draw per figure and fails on tall grids)."""
    ncols = max(1, min(ncols, n))
    nrows = int(math.ceil(n / ncols))
    W = left + ncols * w + (ncols - 1) * wspace + right
    H = top + nrows * h + (nrows - 1) * hspace + bottom
    fig, axes = plt.subplots(nrows, ncols, figsize=(W, H), squeeze=False)
    fig.subplots_adjust(left=left / W, right=1 - right / W, bottom=bottom / H, top=1 - top / H, wspace=wspace / w,
                        hspace=hspace / h)
    flat = list(axes.ravel())
    for ax in flat[n:]:
        ax.set_visible(False)
    return fig, flat[:n]


def runs_text(n):
    return f"{n} ok run" + ("" if n == 1 else "s")


def fmt(x, digits=4):
    if x is None or not math.isfinite(x):
        return "–"
    return f"{x:.{digits}g}"


# ------------------------------------------------------------------------------------------------
# The context every figure reads.
class Context:
    def __init__(self, study, tests, cargo, outdir):
        self.s = study
        self.tests = tests  # a TestSource or None
        self.cargo = cargo
        self.cargo_how = ""
        self.outdir = outdir
        self.notes = []  # report-wide remarks

    # Envelopes of a body signal: from /statistics/envelopes when present, else from the kept trajectories.
    def envelope(self, sig):
        s = self.s
        f = s.f
        if s.has_envelopes and f"{L.STATISTICS_ENVELOPES}/{sig}/{L.SUMMARY_MEAN}" in f:
            g = f[f"{L.STATISTICS_ENVELOPES}/{sig}"]
            env = f[L.STATISTICS_ENVELOPES]
            K = int(env[L.ENVELOPE_RUNS].shape[0]) if L.ENVELOPE_RUNS in env else len(s.kept_ok_runs)
            return (np.asarray(env[L.ENVELOPE_TIME][()], float), np.asarray(g[L.SUMMARY_N][()], float),
                    np.asarray(g[L.SUMMARY_MEAN][()], float), np.asarray(g[L.SUMMARY_QUANTILES][()], float), K,
                    f"/{L.STATISTICS_ENVELOPES}")
        t, S = self.trajectory_samples(sig)
        if S is None:
            return None
        K, T = S.shape[0], S.shape[1]
        C = S.shape[2]
        n = np.zeros(T)
        mean = np.full((T, C), math.nan)
        q = np.full((T, C, len(s.quantile_levels)), math.nan)
        for c in range(C):
            nc, m, _, qq = stats.envelope(S[:, :, c], s.quantile_levels)
            n, mean[:, c], q[:, c, :] = nc, m, qq
        return t, n, mean, q, K, f"the kept trajectories (the file has no /{L.STATISTICS_ENVELOPES})"

    def trajectory_samples(self, sig, transform=None, among=None):
        """(t, S) with S (K, T, C) the signal of every kept ok run (of those in `among`, if given) on the longest
        run's time grid (NaN where a run has no sample); transform maps one run's (T_r, C) array first."""
        s = self.s
        runs = [r for r in s.kept_ok_runs if f"{L.TRAJECTORIES}/{r}/{sig}" in s.f and (among is None or r in among)]
        if not runs:
            return None, None
        data, times = [], []
        for r in runs:
            t = np.asarray(s.f[f"{L.TRAJECTORIES}/{r}/{L.TRAJECTORY_TIME}"][()], float)
            v = np.asarray(s.f[f"{L.TRAJECTORIES}/{r}/{sig}"][()], float)
            if v.ndim == 1:
                v = v[:, None]
            if transform is not None:
                v = transform(v)
            times.append(t)
            data.append(v)
        tl = max(times, key=len)
        T, C = tl.size, data[0].shape[1]
        S = np.full((len(runs), T, C), math.nan)
        for k, (t, v) in enumerate(zip(times, data)):
            m = min(t.size, v.shape[0])
            if m <= T and np.allclose(t[:m], tl[:m], rtol=0, atol=1e-9 * max(1.0, abs(tl[-1]))):
                S[k, :m] = v[:m]
            else:  # another grid: interpolate, NaN outside the run
                for c in range(C):
                    S[k, :, c] = np.interp(tl, t[:m], v[:m, c], left=math.nan, right=math.nan)
        return tl, S

    def nominal(self, sig):
        s = self.s
        run0 = f"{L.TRAJECTORIES}/0"
        if 0 in s.kept_runs and s.ok[0] and f"{run0}/{sig}" in s.f:
            return (np.asarray(s.f[f"{run0}/{L.TRAJECTORY_TIME}"][()], float),
                    np.asarray(s.f[f"{run0}/{sig}"][()], float))
        return None


class TestSource:
    """Test values per quantity, from the CSV (TestData) or from /comparison."""

    def __init__(self, values, drops, illustrative, origin, unknown=()):
        self._values = values  # {quantity: [(drop, value)]}
        self.drops = drops
        self.illustrative = illustrative
        self.origin = origin
        self.unknown = list(unknown)

    def values(self, q):
        return self._values.get(q, [])

    def quantities(self):
        return list(self._values.keys())

    def style(self, drop):
        i = self.drops.index(drop) if drop in self.drops else 0
        return MARKERS[i % len(MARKERS)], TEST_COLOURS[i % len(TEST_COLOURS)]

    def caption(self):
        text = f" Markers: the test drops {', '.join(self.drops)} ({self.origin})."
        if self.illustrative:
            text += " <strong>The test data are ILLUSTRATIVE, not measurements</strong> (their file says so)."
        return text


def choose_cargo(s, requested):
    bodies = []
    for b in s.envelope_bodies() + s.trajectory_bodies() + [n[: -len(".final_x")] for n in s.output_names
                                                            if n.endswith(".final_x")]:
        if b not in bodies:
            bodies.append(b)
    if requested:
        if requested not in bodies:
            raise BadInput(f"--cargo {requested}: expected a body of the study ({', '.join(bodies) or 'none'}), found none of that name")
        return requested, "chosen with --cargo"
    if not bodies:
        return None, "the study has no bodies"
    masses = s.body_masses()
    known = [b for b in bodies if b in masses]
    if known:
        b = max(known, key=lambda x: masses[x])
        return b, f"the heaviest body of the model config ({masses[b]:g} kg); choose another with --cargo"
    for b in bodies:
        if "platform" in b.lower() or "payload" in b.lower():
            return b, "the first body named platform or payload; choose another with --cargo"
    return bodies[0], "the first body of the study; choose another with --cargo"


# ------------------------------------------------------------------------------------------------
# Figure 1: trajectories of every body's mass centre with envelopes.
def body_order(s, bodies, cargo):
    """The cargo first, then the bodies in the order the model config names them, then the rest."""
    named = s.body_order()
    key = lambda b: (b != cargo, named.index(b) if b in named else len(named), b)  # noqa: E731
    return sorted(bodies, key=key)


def body_style(i):
    return {"color": f"C{i % 10}", "ls": ["-", "-.", ":"][(i // 10) % 3]}


def fig_trajectories(ctx):
    s = ctx.s
    bodies = body_order(s, s.envelope_bodies() or s.trajectory_bodies(), ctx.cargo)
    if not bodies:
        raise Skip("the study kept no trajectories of an ok run (--keep-trajectories none, or every kept run failed)")
    if len(s.quantile_levels) != 5:
        raise Skip("the envelopes do not have the five quantile levels of docs/output.md")
    envs, paths = {}, {}
    K, source = 0, ""
    for b in bodies:
        env = ctx.envelope(f"{L.BODIES}/{b}/{L.BODY_POSITION}")
        if env is None:
            continue
        t, n, mean, q, K, source = env
        keep = n >= max(1, math.ceil(K / 2))
        if keep.any():
            envs[b] = (t, keep, mean, q)
            paths[b] = ctx.trajectory_samples(f"{L.BODIES}/{b}/{L.BODY_POSITION}")[1]
    if not envs:
        raise Skip("no body has samples in at least half of the kept runs")
    bodies = [b for b in bodies if b in envs]
    style = {b: body_style(i) for i, b in enumerate(bodies)}
    nominal = {b: ctx.nominal(f"{L.BODIES}/{b}/{L.BODY_POSITION}") for b in bodies}
    have_nominal = any(v is not None for v in nominal.values())
    # (a) overview: side view, its first seconds when bodies appear later (a stage switch), top view.
    t_all = max(envs[b][0][-1] for b in bodies)
    t0 = min(envs[b][0][0] for b in bodies)
    appear = max(envs[b][0][np.argmax(envs[b][1])] for b in bodies)
    zoom = appear > t0 + 1e-9 and appear < 0.5 * t_all
    t_zoom = min(t_all, max(3.0 * appear, 0.1 * t_all)) if zoom else t_all
    fig, axes = plt.subplots(1, 3 if zoom else 2, figsize=(15 if zoom else 11, 5.6))
    ax_side, ax_top = axes[0], axes[-1]
    ax_zoom = axes[1] if zoom else None
    from matplotlib.collections import LineCollection

    for b in bodies:
        t, keep, mean, q = envs[b]
        st = style[b]
        S = paths[b]
        if S is not None:
            S = S[:60]
            views = [(ax_side, 1, slice(None)), (ax_top, 2, slice(None))] + ([(ax_zoom, 1, t <= t_zoom)] if zoom else [])
            for ax, c, sel in views:
                ax.add_collection(LineCollection([np.column_stack([S[k, sel, 0], S[k, sel, c]]) for k in range(S.shape[0])],
                                                 colors=st["color"], linewidths=0.4, alpha=0.15))
        if nominal[b] is not None:
            tn, p = nominal[b]
        else:
            tn, p = t, np.where(keep[:, None], mean, math.nan)
        ax_side.plot(p[:, 0], p[:, 1], lw=1.5, label=b, **st)
        ax_top.plot(p[:, 0], p[:, 2], lw=1.5, **st)
        if zoom:
            z = tn <= t_zoom
            ax_zoom.plot(p[z, 0], p[z, 1], lw=1.5, **st)
    what = s.run_label(0) if have_nominal else "the mean path"
    ax_side.set(xlabel="downrange X [m]", ylabel="altitude Y [m]", title=f"(a) side view: {what} (bold), kept runs (thin)")
    if zoom:
        ax_zoom.set(xlabel="downrange X [m]", ylabel="altitude Y [m]", title=f"(b) side view of the first {t_zoom:.3g} s")
    ax_top.set(xlabel="downrange X [m]", ylabel="cross-range Z [m]", title=f"({'c' if zoom else 'b'}) top view")
    ax_top.set_aspect("equal", adjustable="datalim")
    fig.legend(loc="lower center", ncol=min(len(bodies), 8), frameon=False)
    rows = int(math.ceil(len(bodies) / 8))
    fig.tight_layout(rect=(0, 0.04 + 0.035 * rows, 1, 1))
    n1 = save(fig, ctx.outdir, "fig1a_paths.png")
    views = (f"(a) side view X–Y, (b) its first {t_zoom:.3g} s, where the bodies of a later stage appear and separate, "
             f"(c) top view X–Z" if zoom else "(a) side view X–Y, (b) top view X–Z")
    c1 = (f"Paths of the mass centre of each body (paper Figs. 15–16) in the global frame (X the release heading, Y up, "
          f"Z = X × Y), in m: bold {what + (' (the paths of the nominal inputs)' if have_nominal else '')}, thin up to 60 "
          f"of the {K} kept ok runs. {views} (from above; a wind disperses the drift). A body exists only in the stages "
          f"that have it; bodies whose paths coincide (canopies pulled out together) hide each other.")
    # (b) per body: altitude and downrange against time with the envelopes.
    nb = min(len(bodies), MAX_PANELS // 2)
    fig, flat = grid(2 * nb, 4 if nb > 1 else 2, 2.6, 1.75, left=0.75, right=0.2, top=0.3, bottom=0.85, hspace=0.7,
                     wspace=0.75)
    for i, b in enumerate(bodies[:nb]):
        t, keep, mean, q = envs[b]
        m = np.where(keep[:, None], mean, math.nan)
        qq = np.where(keep[:, None, None], q, math.nan)
        idx = np.flatnonzero(keep)
        lo, hi = t[idx[0]], t[idx[-1]]
        pad = 0.03 * (hi - lo) if hi > lo else 0.1
        col = style[b]["color"]
        for a, c, what_c in ((flat[2 * i], 1, "altitude Y [m]"), (flat[2 * i + 1], 0, "downrange X [m]")):
            a.fill_between(t, qq[:, c, 0], qq[:, c, 4], color=col, alpha=0.18, lw=0)
            a.fill_between(t, qq[:, c, 1], qq[:, c, 3], color=col, alpha=0.4, lw=0)
            a.plot(t, m[:, c], color=col, lw=1.2)
            if nominal[b] is not None:
                tn, p = nominal[b]
                a.plot(tn, p[:, c], color="k", lw=0.7, ls="--")
            a.set_xlim(lo - pad, hi + pad)
            a.set_title(f"{b}: {what_c.split(' [')[0]}", fontsize=8)
            a.set_ylabel(what_c, fontsize=7)
            a.set_xlabel("t [s]", fontsize=7)
            a.tick_params(labelsize=7)
    import matplotlib.patches as mp

    h = [plt.Line2D([], [], color="0.3", lw=1.2, label=f"mean of the kept ok runs"),
         mp.Patch(color="0.3", alpha=0.4, label="2.5–97.5 %"), mp.Patch(color="0.3", alpha=0.18, label="0.135–99.865 %")]
    if have_nominal:
        h.append(plt.Line2D([], [], color="k", lw=0.7, ls="--", label=s.run_label(0)))
    fig.legend(handles=h, loc="lower center", ncol=len(h), frameon=False)
    n2 = save(fig, ctx.outdir, "fig1b_envelopes.png")
    more = f" The first {nb} of {len(bodies)} bodies are shown." if len(bodies) > nb else ""
    c2 = (f"Altitude Y and downrange X [m] of each body's mass centre against t [s], with envelopes over the {K} kept "
          f"ok runs (from {source}): mean (line), 2.5–97.5 % (dark) and 0.135–99.865 % (light) quantile bands "
          f"(linear interpolation at each instant); dashed: {s.run_label(0) if have_nominal else 'no nominal run kept'}. "
          f"Each body is drawn over the time where at least half of the runs ({math.ceil(K / 2)} of {K}) have a "
          f"sample: bodies exist only in some stages, and runs end at their landing; where fewer runs remain the "
          f"mean and bands are over those that do, and can step. With {K} runs the outer band is close to the "
          f"sample min–max." + more)
    return [(n1, c1), (n2, c2)]


# ------------------------------------------------------------------------------------------------
# Figure 2: attitude of the cargo.
def fig_attitude(ctx):
    s = ctx.s
    b = ctx.cargo
    if b is None:
        raise Skip("the study has no bodies")
    if not s.kept_ok_runs:
        raise Skip("the study kept no trajectories of an ok run (--keep-trajectories none, or every kept run failed)")
    attitude = f"{L.BODIES}/{b}/{L.BODY_ATTITUDE}"
    t, S = ctx.trajectory_samples(attitude, transform=stats.attitude_for_envelope)
    if S is None:
        raise Skip(f"the kept runs have no attitude of body '{b}'")
    S = np.degrees(S)
    K = S.shape[0]
    fig, axes = plt.subplots(3, 1, figsize=(11, 9), sharex=True)
    keep_min = max(1, math.ceil(K / 2))
    nom = None
    run0 = f"{L.TRAJECTORIES}/0"
    if 0 in s.kept_ok_runs and f"{run0}/{attitude}" in s.f:
        nom = np.degrees(stats.attitude_for_envelope(np.asarray(s.f[f"{run0}/{attitude}"][()], float)))
        tn = np.asarray(s.f[f"{run0}/{L.TRAJECTORY_TIME}"][()], float)
    names = ["roll (about X)", "pitch (about Z)", "yaw (about Y), unwrapped"]
    for c, ax in enumerate(axes):
        n, mean, _, q = stats.envelope(S[:, :, c], s.quantile_levels)
        keep = n >= keep_min
        mean = np.where(keep, mean, math.nan)
        q = np.where(keep[:, None], q, math.nan)
        ax.fill_between(t, q[:, 0], q[:, 4], color="C0", alpha=0.18, lw=0, label="0.135–99.865 %")
        ax.fill_between(t, q[:, 1], q[:, 3], color="C0", alpha=0.38, lw=0, label="2.5–97.5 %")
        ax.plot(t, mean, color="C0", lw=1.4, label=f"mean of {K} runs")
        if nom is not None:
            ax.plot(tn, nom[:, c], color="k", lw=0.8, ls="--", label=s.run_label(0))
        ax.set_ylabel(f"{names[c]} [deg]")
    axes[0].legend(loc="upper right", ncol=4)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(f"Attitude of the cargo '{b}'")
    fig.tight_layout()
    name = save(fig, ctx.outdir, "fig2_cargo_attitude.png")
    caption = (f"Attitude of the cargo body '{b}' ({ctx.cargo_how}) against t [s] (paper Fig. 17), in degrees, in the "
               f"file's convention R = Ry(yaw)·Rz(pitch)·Rx(roll): pitch is the elevation of the body's X axis above "
               f"the horizontal (within ±90°), yaw its heading about the vertical Y, roll the bank about the X axis "
               f"(±180°). Mean (line), 2.5–97.5 % (dark) and 0.135–99.865 % (light) quantile bands over the {K} kept "
               f"ok runs, drawn where at least {keep_min} of them have a sample; dashed: "
               f"{s.run_label(0) if nom is not None else 'no nominal run kept'}. The bands are computed here from the "
               f"kept trajectories with each run's yaw followed continuously, so for yaw they differ from "
               f"/statistics/envelopes: a cargo that keeps turning goes past ±180° instead of jumping by 360°, and "
               f"where the X axis passes the vertical (pitch reaches ±90°, when the nose goes over) the file's yaw and "
               f"roll jump by 180°; the yaw here is continued through that jump (it is the heading of the X axis as a "
               f"line, modulo 180°), the roll is left as it is. Near pitch ±90° roll and yaw are ill-conditioned: they swing "
               f"together by up to 180° (roll ≈ −yaw) while the attitude itself changes little, which is what the "
               f"spikes of both bands while the cargo pitches steeply are.")
    return [(name, caption)]


# ------------------------------------------------------------------------------------------------
# Figures 3 and 4: phase durations and key times against the test data.
def _strip(ax, values, st, tests_vals, tests, title):
    """One quantity: the ok runs' values (dots), quantile bands, mean ± 3σ, min–max, the test values."""
    q = st["quantiles"]
    v = stats.finite(values)
    rng = np.random.default_rng(0)
    if v.size:
        ax.scatter(v, -0.3 + 0.12 * rng.uniform(-1, 1, v.size), s=5, color="0.45", alpha=0.6, lw=0, zorder=2)
    if np.all(np.isfinite(q)):
        ax.barh(0, q[4] - q[0], left=q[0], height=0.36, color="C0", alpha=0.2, zorder=1)
        ax.barh(0, q[3] - q[1], left=q[1], height=0.36, color="C0", alpha=0.45, zorder=1)
        ax.plot([q[2], q[2]], [-0.18, 0.18], color="C0", lw=1.5, zorder=3)
    if math.isfinite(st["mean"]):
        sd = st["std"] if math.isfinite(st["std"]) else 0.0
        ax.errorbar([st["mean"]], [0.38], xerr=[[3 * sd], [3 * sd]], fmt="D", ms=4, color="C1", capsize=3, lw=1.1, zorder=3)
    if math.isfinite(st["min"]):
        ax.plot([st["min"], st["max"]], [-0.48, -0.48], color="0.3", lw=0.8, marker="|", ms=6)
    for d, x in tests_vals:
        mk, col = tests.style(d)
        ax.plot([x], [0], marker=mk, ms=7, color=col, mec="k", mew=0.5, ls="none", zorder=4)
    ax.set_ylim(-0.62, 0.6)
    ax.set_yticks([])
    ax.set_title(title, loc="left")
    ax.grid(axis="y", visible=False)
    lo = [x for x in [st["min"], st["mean"] - 3 * (st["std"] if math.isfinite(st["std"]) else 0), q[0]] if math.isfinite(x)]
    hi = [x for x in [st["max"], st["mean"] + 3 * (st["std"] if math.isfinite(st["std"]) else 0), q[4]] if math.isfinite(x)]
    lo += [x for _, x in tests_vals]
    hi += [x for _, x in tests_vals]
    if lo and hi:
        a, b = min(lo), max(hi)
        pad = 0.06 * (b - a) if b > a else max(1e-3, 0.05 * abs(a))
        ax.set_xlim(a - pad, b + pad)


def _strip_legend(fig, tests):
    import matplotlib.patches as mp

    h = [plt.Line2D([], [], color="0.45", marker="o", ms=3, ls="none", label="ok runs"),
         mp.Patch(color="C0", alpha=0.45, label="2.5–97.5 %"), mp.Patch(color="C0", alpha=0.2, label="0.135–99.865 %"),
         plt.Line2D([], [], color="C0", lw=1.5, label="median"),
         plt.Line2D([], [], color="C1", marker="D", ms=4, label="mean ± 3σ"),
         plt.Line2D([], [], color="0.3", marker="|", label="min – max")]
    if tests is not None:
        for d in tests.drops:
            mk, col = tests.style(d)
            h.append(plt.Line2D([], [], marker=mk, color=col, mec="k", mew=0.5, ls="none", ms=7,
                                label=f"test {d}" + (" (illustrative)" if tests.illustrative else "")))
    return h


def _strips(ctx, items, fname, title, what):
    """items: [(label, values over ok runs, stats dict, test values)]."""
    n = min(len(items), MAX_PANELS)
    ncols = 1 if n <= 6 else 2
    h = _strip_legend(fig=None, tests=ctx.tests)
    legend_rows = int(math.ceil(len(h) / 5))
    fig, axes = grid(n, ncols, 5.9, 0.5 if n > 3 else 0.8, left=0.25, right=0.25, top=0.6, bottom=0.35 + 0.25 * legend_rows, hspace=0.6,
                     wspace=0.5)
    for ax, (label, v, st, tv) in zip(axes, items[:n]):
        _strip(ax, v, st, tv, ctx.tests, f"{label} [s]   n = {st['n']}, mean {fmt(st['mean'])} s, σ {fmt(st['std'], 3)} s")
    fig.suptitle(title, x=0.01, ha="left", fontsize=10)
    fig.legend(handles=h, loc="lower center", ncol=min(len(h), 5), frameon=False)
    name = save(fig, ctx.outdir, fname)
    more = f" The first {MAX_PANELS} of {len(items)} are shown." if len(items) > n else ""
    return name, more


def _quantity_stats(ctx, stored, name, values):
    st = stored.get(name)
    if st is None or st.get("n", 0) == 0 and stats.finite(values).size:
        st = stats.summary(values, ctx.s.quantile_levels)
    st = dict(st)
    st["n"] = int(st["n"]) if math.isfinite(st["n"]) else 0
    return st


def fig_phases(ctx):
    s = ctx.s
    if not s.phases:
        raise Skip("the study has no phases (no /phases group: the model defines no [[phase]], or the study was made "
                   "before ppsim wrote phases)")
    items = []
    for j, ph in enumerate(s.phases):
        v = s.ok_column(s.phase_duration[:, j])
        st = _quantity_stats(ctx, s.stats_phases, ph["name"], v)
        tv = ctx.tests.values("phase:" + ph["name"]) if ctx.tests else []
        items.append((ph["name"], v, st, tv))
    if not any(it[2]["n"] for it in items) and not any(it[3] for it in items):
        raise Skip("no phase was completed in any ok run")
    name, more = _strips(ctx, items, "fig3_phases.png", "Phase durations", "phase")
    defs = "; ".join(f"{p['name']} = t({('|'.join(p['end']))}, {p['end_pick']}) − t({('|'.join(p['start']))}, "
                     f"{p['start_pick']})" for p in s.phases[:12])
    drops = ""
    if ctx.tests is not None and ctx.tests.origin.startswith("from ") and f"/{L.COMPARISON}" not in ctx.tests.origin:
        drops = (" A drop's phase durations come from its own event times: an event at t = 0 in every run (the time "
                 "origin) is at 0 in the drop too, and a start or end of several events uses those the drop has.")
    caption = (f"Phase durations [s] (paper Fig. 18), one strip per phase over the {runs_text(s.n_ok)} (n per phase: "
               f"the runs that completed it): grey dots the runs, bands the 2.5–97.5 % and 0.135–99.865 % quantiles "
               f"(linear interpolation), line the median, diamond the mean with ±3σ, bar min–max. Definitions: {defs}."
               + more + (ctx.tests.caption() + drops if ctx.tests else " No test data given (--tests)."))
    return [(name, caption)]


def keytime_columns(s, merge="exact"):
    """The key times reached in some ok run and not constant, as [(label, column, group)]; columns that
    carry the same information are merged into one entry whose group lists them all: merge = "exact"
    (equal in every run), "offset" (a constant apart: the same distribution shifted) or "ranks" (the
    same order of the runs). Also [(name, value)] of the constant ones and the names never reached."""
    const, never, seen = [], [], []
    for j, e in enumerate(s.event_names):
        v = s.key_time[s.ok, j]
        f = stats.finite(v)
        if f.size == 0:
            never.append(e)
            continue
        if f.size >= 2 and np.ptp(f) == 0 and np.isfinite(v).all():
            const.append((e, float(f[0])))
            continue
        fin = np.isfinite(v)
        if merge == "ranks":
            key = np.where(fin, stats.rankdata(np.where(fin, v, np.inf)), -1.0)
        elif merge == "offset":
            key = np.where(fin, v - f[0], math.nan)
        else:
            key = v
        scale = 1e-9 * max(1.0, float(np.abs(f).max()))
        for k, (lab, jj, kk, group) in enumerate(seen):
            fk = np.isfinite(kk)
            if np.array_equal(fk, np.isfinite(key)):
                d = kk[fk] - key[fk]
                if d.size and np.all(np.abs(d - (d[0] if merge == "offset" else 0.0)) <= scale):
                    group.append(e)
                    break
        else:
            seen.append((e, j, key, [e]))
    out = [(g[0] if len(g) == 1 else f"{g[0]} (+{len(g) - 1})", j, g) for _, j, _, g in seen]
    return out, const, never


def merged_text(cols, how):
    groups = [g for _, _, g in cols if len(g) > 1]
    if not groups:
        return ""
    return (f" Merged, as they are {how} in every run: " + "; ".join(f"{g[0]} (+{len(g) - 1}) = " + ", ".join(g)
                                                                   for g in groups) + ".")


def fig_keytimes(ctx):
    s = ctx.s
    if not s.event_names:
        raise Skip("the model has no events, so the study has no key times")
    cols, const, never = keytime_columns(s, "exact")
    items = []
    for lab, j, group in cols:
        v = s.key_time[s.ok, j]
        st = _quantity_stats(ctx, s.stats_keytimes, s.event_names[j], v)
        tv = []
        if ctx.tests:
            for e in group:
                tv = tv or ctx.tests.values(e)
        items.append((" = ".join(group), v, st, tv))
    # Test values of key times the study did not vary or never reached still get a strip.
    if ctx.tests:
        for e, c in const:
            if ctx.tests.values(e):
                j = s.event_names.index(e)
                items.append((e, s.key_time[s.ok, j], _quantity_stats(ctx, s.stats_keytimes, e, s.key_time[s.ok, j]),
                              ctx.tests.values(e)))
        for e in never:
            if ctx.tests.values(e):
                items.append((e + " (never reached)", np.array([]), stats.summary([], s.quantile_levels), ctx.tests.values(e)))
    if not items:
        raise Skip("no key time varies over the ok runs" if const else "no key time was reached in any ok run")

    def order(it):
        m = it[2]["mean"]
        return m if math.isfinite(m) else min([x for _, x in it[3]] or [math.inf])

    items.sort(key=order)
    name, more = _strips(ctx, items, "fig4_keytimes.png", "Key times", "key time")
    extra = ""
    if const:
        extra += " Not shown, the same in every ok run: " + ", ".join(f"{e} ({fmt(c)} s)" for e, c in const) + "."
    if never:
        extra += " Never reached in an ok run: " + ", ".join(never) + "."
    caption = (f"Key times [s] from the cargo clearing the ramp (paper Fig. 19), one strip per key time over the "
               f"{runs_text(s.n_ok)} (n: the runs that reached it), sorted by mean; grey dots the runs, bands the "
               f"2.5–97.5 % and 0.135–99.865 % quantiles (linear interpolation), line the median, diamond the mean "
               f"with ±3σ, bar min–max. Key times equal in every run share a strip (a = b)." + extra + more
               + (ctx.tests.caption() if ctx.tests else " No test data given (--tests)."))
    return [(name, caption)]


# ------------------------------------------------------------------------------------------------
# Figure 5: histograms and empirical CDFs of the key times.
def fig_distributions(ctx):
    s = ctx.s
    if not s.event_names:
        raise Skip("the model has no events, so the study has no key times")
    if s.n_ok < 2:
        raise Skip(f"{runs_text(s.n_ok)}: there is no distribution to show")
    cols, const, never = keytime_columns(s, "offset")
    if not cols:
        raise Skip("no key time varies over the ok runs" if const else "no key time was reached in any ok run")
    n = min(len(cols), MAX_PANELS)
    ncols = 4 if n > 6 else min(n, 3)
    fig, axes = grid(n, ncols, 2.5, 1.6, left=0.6, right=0.55, top=0.2, bottom=0.45, hspace=0.75, wspace=0.85)
    for i, (ax, (lab, j, group)) in enumerate(zip(axes, cols[:n])):
        v = stats.finite(s.key_time[s.ok, j])
        bins = int(min(30, max(5, math.ceil(math.sqrt(v.size)))))
        ax.hist(v, bins=bins, color="C0", alpha=0.55, edgecolor="C0")
        if i % ncols == 0:
            ax.set_ylabel("runs per bin", fontsize=7)
        ax2 = ax.twinx()
        xs = np.sort(v)
        ax2.step(np.r_[xs[0], xs], np.r_[0, np.arange(1, xs.size + 1) / xs.size], where="post", color="C3", lw=1.2)
        ax2.set_ylim(0, 1.02)
        if i % ncols == ncols - 1 or i == n - 1:
            ax2.set_ylabel("ECDF", fontsize=7, color="C3")
        else:
            ax2.set_yticklabels([])
        ax2.tick_params(axis="y", labelsize=7, colors="C3")
        ax2.grid(False)
        ax.set_title(f"{group[0]}" + (f" (+{len(group) - 1} shifted)" if len(group) > 1 else "") + f", n = {v.size}",
                     fontsize=8)
        ax.set_xlabel("t [s]", fontsize=8)
        ax.tick_params(labelsize=7)
    name = save(fig, ctx.outdir, "fig5_keytime_distributions.png")
    more = f" The first {MAX_PANELS} of {len(cols)} are shown." if len(cols) > n else ""
    caption = (f"Distribution of each key time over the {runs_text(s.n_ok)}: histogram (blue, runs per bin, left axis; "
               f"√n bins, 5 to 30) and empirical CDF (red, fraction of the n runs that reached it at or before t, right "
               f"axis); t in s. n is the number of ok runs that reached the key time; key times that are the same "
               f"in every run are left out." + merged_text(cols, "a constant apart (the same distribution, shifted)")
               + more)
    return [(name, caption)]


# ------------------------------------------------------------------------------------------------
# Figure 6: the peak line force (opening shock) per line.
def fig_peak_forces(ctx):
    s = ctx.s
    lines = s.line_names()
    if not lines:
        raise Skip("the study has no <line>.peak_tension outputs")
    data = []
    for l in lines:
        v = stats.finite(s.ok_column(s.output(l + ".peak_tension")))
        if v.size and v.max() > 0:
            data.append((l, v / 1e3))
    if not data:
        raise Skip("no line carried tension in any ok run")
    data.sort(key=lambda d: np.median(d[1]))
    fig, ax = plt.subplots(figsize=(10, max(2.6, 1.2 + 0.38 * len(data))))
    pos = np.arange(len(data))
    ax.boxplot([d[1] for d in data], positions=pos, vert=False, whis=(0, 100), widths=0.55, showmeans=True,
               medianprops={"color": "C0", "lw": 1.5}, meanprops={"marker": "D", "markersize": 4, "markerfacecolor": "C1",
                                                                  "markeredgecolor": "C1"})
    rng = np.random.default_rng(0)
    for i, (_, v) in enumerate(data):
        ax.scatter(v, i + 0.1 * rng.uniform(-1, 1, v.size), s=4, color="0.4", alpha=0.5, lw=0, zorder=3)
    ax.set_yticks(pos)
    ax.set_yticklabels([f"{l} (n = {v.size})" for l, v in data])
    lo = min(np.min(d[1]) for d in data)
    hi = max(np.max(d[1]) for d in data)
    log = lo > 0 and hi / lo > 30
    if log:
        import matplotlib.ticker as mt

        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(mt.FuncFormatter(lambda x, _: f"{x:g}"))
        ax.xaxis.set_minor_formatter(mt.FuncFormatter(lambda x, _: f"{x:g}" if f"{x:.0e}"[0] in "25" else ""))
    ax.set_xlabel("peak tension [kN]" + (" (log scale)" if log else ""))
    ax.set_title("Peak line force (opening shock) per line")
    fig.tight_layout()
    name = save(fig, ctx.outdir, "fig6_peak_line_force.png")
    left = [l for l in lines if l not in [d[0] for d in data]]
    caption = (f"Peak tension [kN] of each line over the {runs_text(s.n_ok)} (output &lt;line&gt;.peak_tension: the "
               f"largest tension of the run, over the samples every simulation.output_interval, so a very short peak "
               f"can be missed): box the quartiles, whiskers min–max, line the median, diamond the mean, dots the runs; "
               f"sorted by median. Every line with a nonzero peak in some run is shown (the opening shocks are on the "
               f"canopies' suspension lines and risers)." + (f" Never loaded: {', '.join(left)}." if left else ""))
    return [(name, caption)]


# ------------------------------------------------------------------------------------------------
# Figure 7: landing scatter with covariance ellipses.
def landing_points(ctx):
    s = ctx.s
    e = s.landing_event()
    if e is not None:
        j = s.event_names.index(e)
        p = s.key_position[s.ok, j]
        return p[:, [0, 2]], f"the position of event '{e}' (/keytimes/position: the touchdown point)"
    b = ctx.cargo
    if b and f"{b}.final_x" in s.output_names and f"{b}.final_z" in s.output_names:
        return (np.column_stack([s.ok_column(s.output(f"{b}.final_x")), s.ok_column(s.output(f"{b}.final_z"))]),
                f"the final position of the cargo '{b}' (outputs {b}.final_x, {b}.final_z; the model has no landing event)")
    return None, ""


def fig_landing(ctx):
    s = ctx.s
    pts, source = landing_points(ctx)
    if pts is None:
        raise Skip("the study has no landing event with a position and no final position of the cargo")
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if pts.shape[0] == 0:
        raise Skip(f"no ok run has a finite landing point ({source})")
    fig, ax = plt.subplots(figsize=(8, 7))
    ax.scatter(pts[:, 0], pts[:, 1], s=12, color="0.35", alpha=0.7, lw=0, label=f"{pts.shape[0]} ok runs", zorder=3)
    m = pts.mean(axis=0)
    ax.plot([m[0]], [m[1]], marker="+", ms=14, mew=2, color="C3", ls="none", label="mean", zorder=4)
    note = ""
    inside_text = []
    if pts.shape[0] >= 3:
        C = np.cov(pts.T, ddof=1)
        made = False
        for k, p in enumerate(stats.SIGMA_PROBABILITIES, 1):
            r = stats.sigma_radius(p)
            e = stats.covariance_ellipse(pts, r)
            if e is None:
                break
            made = True
            ax.plot(e[:, 0], e[:, 1], color=f"C{k - 1}", lw=1.4, label=f"{k}σ ellipse ({100 * p:.2f} %, r = {r:.3f})")
            frac = np.mean(stats.mahalanobis(pts, m, C) <= r)
            inside_text.append(f"{k}σ: {100 * frac:.0f} % of the runs inside (normal: {100 * p:.1f} %)")
        if not made:
            note = " The covariance is singular (the points lie on a line), so no ellipse is drawn."
        sx, sz = math.sqrt(C[0, 0]), math.sqrt(C[1, 1])
        rho = C[0, 1] / (sx * sz) if sx > 0 and sz > 0 else math.nan
        stats_text = f"mean ({m[0]:.1f}, {m[1]:.1f}) m; σX {sx:.1f} m, σZ {sz:.1f} m, ρ {fmt(rho, 2)}"
    else:
        note = f" With {pts.shape[0]} point(s) there is no covariance to draw ellipses from (3 are needed)."
        stats_text = f"mean ({m[0]:.1f}, {m[1]:.1f}) m"
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("downrange X [m]")
    ax.set_ylabel("cross-range Z [m]")
    ax.set_title("Landing points\n" + stats_text)
    ax.legend(loc="best")
    fig.tight_layout()
    name = save(fig, ctx.outdir, "fig7_landing.png")
    caption = (f"Landing points in the horizontal plane (X downrange along the release heading, Z cross-range = X × Y), "
               f"in m, over the {pts.shape[0]} ok runs with a landing point: {source}. The kσ ellipses are "
               f"(x − m)ᵀ C⁻¹ (x − m) = r², m the mean and C the sample covariance, r = √(−2 ln(1 − p)) the radius "
               f"that holds probability p of a bivariate normal (χ² with 2 degrees of freedom): p = 39.35, 86.47, "
               f"98.89 % for r = 1, 2, 3. " + ("; ".join(inside_text) + "." if inside_text else "") + note)
    return [(name, caption)]


# ------------------------------------------------------------------------------------------------
# Figure 8: tornado charts of Spearman and partial rank correlation.
def short_input_names(names):
    """'stage[descent].parachute[main1].fill_constant' -> 'main1.fill_constant'; full names where two collide."""
    import re

    short = []
    for n in names:
        t = re.sub(r"^stage\[[^\]]*\]\.", "", n)
        t = re.sub(r"^environment\.", "", t)
        t = re.sub(r"\b[a-z_]+\[([^\]\d][^\]]*)\]", r"\1", t)
        short.append(t)
    for i, t in enumerate(short):
        if short.count(t) > 1:
            short[i] = names[i]
    return short


def sensitivity_outputs(s):
    out = []
    cols, _, _ = keytime_columns(s, "ranks")
    for lab, j, group in cols:
        out.append((lab, s.key_time[:, j], "s"))
    e = s.landing_event()
    for cand in ([f"{e}.speed"] if e else []):
        if cand in s.output_names:
            out.append((f"landing speed {cand}", s.output(cand), "m/s"))
    return out


def sensitivity(s, y):
    """Spearman and PRCC of every varying input with y over the ok runs where y is finite. A categorical of three
    or more labels is left out: its numbers are label indices in file order, so a rank correlation with them
    means nothing (Figure 10 splits the outputs by such choices instead)."""
    rows = s.ok & np.isfinite(y)
    X = s.inputs[rows]
    ordered = [len(getattr(s, "input_labels", [[]] * X.shape[1])[j]) <= 2 for j in range(X.shape[1])]
    keep = ([j for j in range(X.shape[1]) if ordered[j] and np.all(np.isfinite(X[:, j])) and np.ptp(X[:, j]) > 0]
            if X.size else [])
    X = X[:, keep]
    yy = y[rows]
    n = yy.size
    sp = np.array([stats.spearman(X[:, j], yy) for j in range(X.shape[1])]) if n >= 3 else np.full(len(keep), math.nan)
    pr = stats.prcc(X, yy) if len(keep) else np.zeros(0)
    return keep, sp, pr, n


def bar_panels(n, rows):
    """The grid of Figure 8's panels: n panels of horizontal bars, `rows` bars deep."""
    ncols = 3 if n > 4 else min(n, 2)
    return grid(n, ncols, 3.1, 0.3 + 0.26 * rows, left=1.9, right=0.2, top=0.3, bottom=0.85, hspace=0.75, wspace=2.0)


def finish_bar_panel(ax, title, xlabel):
    ax.set_title(title, fontsize=8)
    ax.tick_params(axis="x", labelsize=7)
    ax.set_xlabel(xlabel, fontsize=7)
    ax.grid(axis="y", visible=False)


def pair_legend(fig, labels):
    """The legend of two bar colours, C<k> with its label, below the panels."""
    handles = [plt.Rectangle((0, 0), 1, 1, color=c, label=lab) for c, lab in labels]
    fig.legend(handles=handles, loc="lower center", ncol=2, frameon=False)


def fig_sensitivity(ctx):
    s = ctx.s
    P = len(s.input_names)
    if P == 0:
        raise Skip("the study has no dispersed inputs")
    outs = sensitivity_outputs(s)
    merged = merged_text(keytime_columns(s, "ranks")[0], "in the same order (identical ranks)")
    if not outs:
        raise Skip("no key time varies over the ok runs, and there is no landing speed")
    short = short_input_names(s.input_names)
    panels = []
    for lab, y, unit in outs:
        keep, sp, pr, n = sensitivity(s, y)
        if n < 3 or not len(keep):
            continue
        score = np.nan_to_num(np.maximum(np.abs(sp), np.nan_to_num(np.abs(pr))), nan=0.0)
        order = np.argsort(-score)[:10]
        panels.append((lab, unit, [keep[i] for i in order], sp[order], pr[order], n, len(keep)))
    if not panels:
        raise Skip(f"too few ok runs with finite key times ({s.n_ok}; 3 are needed for a rank correlation)")
    n = min(len(panels), MAX_PANELS)
    fig, axes = bar_panels(n, max(len(p[2]) for p in panels[:n]))
    any_prcc = False
    crit_text = set()
    for ax, (lab, unit, idx, sp, pr, nn, pk) in zip(axes, panels[:n]):
        y = np.arange(len(idx))[::-1]
        ax.barh(y + 0.2, sp, height=0.38, color="C0", label="Spearman ρ")
        has_pr = np.isfinite(pr).any()
        any_prcc = any_prcc or has_pr
        ax.barh(y - 0.2, np.nan_to_num(pr), height=0.38, color="C1", label="PRCC")
        ax.set_yticks(y)
        ax.set_yticklabels([short[i] for i in idx], fontsize=7)
        ax.set_xlim(-1.05, 1.05)
        ax.axvline(0, color="k", lw=0.6)
        c1 = stats.correlation_critical(nn)
        c2 = stats.correlation_critical(nn, pk - 1)
        for c, col in ((c1, "C0"), (c2, "C1")):
            if math.isfinite(c):
                ax.axvspan(-c, c, color=col, alpha=0.07, lw=0)
        crit_text.add((nn, pk, fmt(c1, 2), fmt(c2, 2)))
        finish_bar_panel(ax, f"{lab} [{unit}], n = {nn}", "rank correlation")
    pair_legend(fig, [("C0", "Spearman ρ"), ("C1", "PRCC (partial rank correlation)")])
    name = save(fig, ctx.outdir, "fig8_sensitivity.png")
    crit = "; ".join(f"n = {a}, {b} inputs: |ρ| &lt; {c}, |PRCC| &lt; {d}" for a, b, c, d in sorted(crit_text))
    caption = (f"Input–output sensitivity: for each key time (and the landing speed) the ten inputs with the largest "
               f"|Spearman ρ| or |PRCC| over the ok runs that reached it (n). Spearman ρ: the correlation of the ranks "
               f"of an input and of the output. PRCC: inputs and output rank-transformed, the other inputs regressed "
               f"out of both by least squares, the residuals correlated; it isolates one input's monotone effect. The "
               f"shaded bands are the values not distinguishable from 0 at the 5 % level (Fisher z, "
               f"1/√(n − 3 − k) with k inputs held): {crit}.{merged} Inputs constant over the runs are left out, and so are "
               f"categorical choices of three or more labels (their numbers are label indices; Figure 10 splits by "
               f"them). Input names are shortened (the table of inputs "
               f"gives the full paths)."
               + ("" if any_prcc else " PRCC is not defined here: it needs at least P + 3 runs for P varying inputs."))
    images = [(name, caption)]
    if s.sobol is not None:
        images += fig_sobol(ctx, [lab for lab, _, _ in outs])
    return images


def sobol_panels(s, labels):
    """The /statistics/sobol rows of the quantities of Figure 8 (key times by name, the landing speed as its
    output) that have finite indices: [(title, row)]."""
    d = s.sobol
    rows = []
    for lab in labels:
        q = lab.split(" ")[-1] if lab.startswith("landing speed ") else lab
        for cand in (q, "output:" + q):
            if cand in d["quantities"]:
                i = d["quantities"].index(cand)
                if np.isfinite(d[L.SOBOL_TOTAL][i]).any():
                    rows.append((lab, i))
                break
    return rows


def fig_sobol(ctx, labels):
    d = ctx.s.sobol
    panels = sobol_panels(ctx.s, labels)
    if not panels:
        return []
    short = short_input_names(d["parameters"])
    n = min(len(panels), MAX_PANELS)
    top = min(10, len(short))
    fig, axes = bar_panels(n, top)
    for ax, (lab, i) in zip(axes, panels[:n]):
        first, total = d[L.SOBOL_FIRST][i], d[L.SOBOL_TOTAL][i]
        fci, tci = d[L.SOBOL_FIRST_CI][i], d[L.SOBOL_TOTAL_CI][i]
        order = np.argsort(-np.nan_to_num(total, nan=-1.0))[:top]
        y = np.arange(len(order))[::-1]
        for off, v, ci, col in ((0.2, first, fci, "C2"), (-0.2, total, tci, "C3")):
            vv = np.nan_to_num(v[order])
            lo, hi = np.nan_to_num(ci[order, 0], nan=0.0), np.nan_to_num(ci[order, 1], nan=0.0)
            err = np.vstack([np.maximum(vv - lo, 0.0), np.maximum(hi - vv, 0.0)])
            ax.barh(y + off, vv, height=0.38, color=col, xerr=err, error_kw={"lw": 0.7, "capsize": 1.5})
        ax.set_yticks(y)
        ax.set_yticklabels([short[j] for j in order], fontsize=7)
        ax.set_xlim(-0.1, 1.1)
        ax.axvline(0, color="k", lw=0.6)
        finish_bar_panel(ax, f"{lab}, {int(d[L.SOBOL_BLOCKS][i])} blocks; Σ S_i = {fmt(np.nansum(first), 3)}", "Sobol index")
    pair_legend(fig, [("C2", "first order S_i (Saltelli 2010)"), ("C3", "total ST_i (Jansen)")])
    name = save(fig, ctx.outdir, "fig8_sobol.png")
    caption = (f"Variance-based sensitivity (the study is sampled with saltelli: N = {d['base_rows']} blocks of A, B and "
               f"the P = {len(short)} mixes A_B^(i)): per quantity of Figure 8a the inputs with the largest total index. "
               f"S_i: the share of the variance that input i explains alone; ST_i: its share with every interaction "
               f"it takes part in (ST_i − S_i is its interactions; Σ S_i &lt; 1 means interactions). Error bars: "
               f"{100 * d['confidence']:g} % bootstrap intervals over the blocks (blocks with a failed run or an "
               f"unreached quantity left out). Unlike the rank correlations beside them, these do not assume a "
               f"monotone effect (docs/dispersions.md says when each is the right tool).")
    return [(name, caption)]


# ------------------------------------------------------------------------------------------------
# Figure 9: convergence of mean and σ with the number of runs.
def fig_convergence(ctx):
    s = ctx.s
    if not s.event_names:
        raise Skip("the model has no events, so the study has no key times")
    cols, const, never = keytime_columns(s, "offset")
    if not cols:
        raise Skip("no key time varies over the ok runs" if const else "no key time was reached in any ok run")
    if s.n_ok < 2:
        raise Skip(f"{runs_text(s.n_ok)}: a running σ needs at least 2")
    n = min(len(cols), 24)
    # two key times per row, each a (mean, σ) pair
    fig, flat = grid(2 * n, 4, 2.5, 1.55, left=0.7, right=0.2, top=0.3, bottom=0.45, hspace=0.7, wspace=0.75)
    for i, (lab, j, group) in enumerate(cols[:n]):
        v = s.key_time[s.ok, j]
        k, mean, std, sem, ses = stats.running_moments(v)
        am, asd = flat[2 * i], flat[2 * i + 1]
        am.fill_between(k, mean - sem, mean + sem, color="C0", alpha=0.25, lw=0)
        am.plot(k, mean, color="C0", lw=1.2)
        am.axhline(mean[-1], color="k", lw=0.6, ls=":")
        asd.fill_between(k, std - ses, std + ses, color="C1", alpha=0.25, lw=0)
        asd.plot(k, std, color="C1", lw=1.2)
        asd.axhline(std[-1], color="k", lw=0.6, ls=":")
        lab = group[0] + (f" (+{len(group) - 1} shifted)" if len(group) > 1 else "")
        am.set_title(f"{lab}: mean [s]", fontsize=8)
        asd.set_title(f"{lab}: σ [s]", fontsize=8)
        for a in (am, asd):
            a.tick_params(labelsize=7)
            a.set_xlabel("runs n", fontsize=7)
            a.ticklabel_format(axis="y", useOffset=False, style="plain")
    name = save(fig, ctx.outdir, "fig9_convergence.png")
    more = f" The first {n} of {len(cols)} key times are shown." if len(cols) > n else ""
    caption = (f"Convergence with the number of runs: for each key time the mean (blue) and σ (orange, n − 1) [s] over "
               f"the first n of the ok runs that reached it, in run order (run 0, the nominal run, included as in the "
               f"file's statistics), up to the {runs_text(s.n_ok)}; bands ±1 standard error, SE(mean) = s/√n and SE(σ) "
               f"from the fourth moment (docs/output.md; from n = 4); dotted the final value. With Latin hypercube "
               f"sampling the first n runs are not a Latin hypercube of size n, but still an unbiased sample."
               + merged_text(cols, "a constant apart (their σ and convergence are the same; the means differ by that "
                             "constant)") + more)
    return [(name, caption)]


# ------------------------------------------------------------------------------------------------
# Figure 10: the failure scenarios (the runs' choices off their nominal values, Study.scenarios).
SCENARIO_LINES = 8  # the most loaded lines shown


def scenario_colour(k, name):
    return "0.45" if name.startswith("two or more") else f"C{k % 10}"


def scenario_quantities(ctx):
    """[(title, unit, values over all runs)]: the landing speed (the landing event's body speed, else the cargo's
    final speed), then the peak tension [kN] of the SCENARIO_LINES lines with the largest peak in some ok run."""
    s = ctx.s
    out = []
    e = s.landing_event()
    if e is not None and s.output(f"{e}.speed") is not None:
        out.append((f"landing speed ({e}.speed)", "m/s", s.output(f"{e}.speed")))
    elif ctx.cargo and s.output(f"{ctx.cargo}.final_speed") is not None:
        out.append((f"final speed of {ctx.cargo}", "m/s", s.output(f"{ctx.cargo}.final_speed")))
    lines = []
    for l in s.line_names():
        v = s.output(l + ".peak_tension")
        ok = stats.finite(s.ok_column(v))
        if ok.size and ok.max() > 0:
            lines.append((ok.max(), l, v))
    lines.sort(key=lambda x: -x[0])
    for _, l, v in lines[:SCENARIO_LINES]:
        out.append((f"{l}.peak_tension", "kN", np.asarray(v, float) / 1e3))
    return out


def fig_scenarios(ctx):
    s = ctx.s
    names, order = s.scenarios()
    if not order:
        raise Skip("the study disperses no choice (bernoulli or categorical: a failure mode, an event's enabled), so "
                   "it has one scenario")
    if len(order) < 2:
        raise Skip(f"every ok run has the same scenario ({order[0][0]})")
    quantities = scenario_quantities(ctx)
    if not quantities:
        raise Skip("the study has no landing speed, final speed or line peak tension to split by scenario")
    names = np.asarray(names, dtype=object)
    labels = [n for n, _ in order]
    colours = {n: scenario_colour(k, n) for k, n in enumerate(labels)}
    made = []
    # (a) the landing speed and the peak loads, one panel each, one box per scenario.
    n = len(quantities)
    ncols = 1 if n == 1 else 3
    fig, axes = grid(n, ncols, 3.6, 0.32 * len(labels) + 0.5, left=0.8, right=0.2, top=0.35,
                     bottom=0.4 + 0.22 * len(labels), hspace=0.75, wspace=0.85)
    rng = np.random.default_rng(0)
    for ax, (title, unit, v) in zip(axes, quantities):
        for i, lab in enumerate(labels):
            sel = s.ok & (names == lab)
            x = stats.finite(np.asarray(v, float)[sel])
            y = len(labels) - 1 - i
            if x.size:
                ax.boxplot([x], positions=[y], vert=False, whis=(0, 100), widths=0.5, showfliers=False,
                           medianprops={"color": colours[lab], "lw": 1.5}, boxprops={"color": colours[lab]},
                           whiskerprops={"color": colours[lab]}, capprops={"color": colours[lab]})
                ax.scatter(x, y + 0.12 * rng.uniform(-1, 1, x.size), s=5, color=colours[lab], alpha=0.6, lw=0, zorder=3)
        ax.set_yticks(range(len(labels)))
        ax.set_yticklabels([f"n = {int(np.sum(s.ok & (names == lab)))}" for lab in reversed(labels)], fontsize=7)
        ax.set_ylim(-0.6, len(labels) - 0.4)
        ax.set_title(title, loc="left", fontsize=8)
        ax.set_xlabel(f"[{unit}]", fontsize=8)
    import matplotlib.patches as mp

    fig.legend(handles=[mp.Patch(color=colours[lab], label=f"{lab}: {cnt} ok runs") for lab, cnt in order],
               loc="lower center", ncol=1, frameon=False, fontsize=7)
    made.append((save(fig, ctx.outdir, "fig10_scenarios.png"),
                 f"The landing speed and the peak line loads split by scenario: a run's scenario is the set of its "
                 f"choices (bernoulli, categorical dispersions: failure modes, events that do not fire) that are off "
                 f"their nominal value (/inputs/labels, /inputs/nominal_values); 'all nominal' is every choice at its "
                 f"nominal value (for a failure study: all canopies open), '1 × path = label' the runs with exactly "
                 f"that one choice off nominal (a wildcard path counts any of its matches: one main failed, one skipped "
                 f"stage), runs with two or more off-nominal choices are pooled. Per panel one box per scenario, top to "
                 f"bottom in the legend's order (whiskers min–max, line the median), dots the ok runs; the "
                 f"{SCENARIO_LINES} lines with the largest peak tension are shown (kN)."))
    # (b) envelopes of the cargo's height and speed per scenario, from the kept trajectories.
    b = ctx.cargo
    if b:
        runs = [r for r in s.kept_ok_runs if f"{L.TRAJECTORIES}/{r}/{L.BODIES}/{b}/{L.BODY_POSITION}" in s.f]
        if runs:
            fig, (ax_h, ax_v) = plt.subplots(1, 2, figsize=(12, 4.6))
            drawn = []
            for lab in labels:
                rr = [r for r in runs if names[r] == lab]
                if not rr:
                    continue
                t, pos = ctx.trajectory_samples(f"{L.BODIES}/{b}/{L.BODY_POSITION}", among=set(rr))
                _, vel = ctx.trajectory_samples(f"{L.BODIES}/{b}/{L.BODY_VELOCITY}", among=set(rr))
                if pos is None or vel is None:
                    continue
                for ax, S in ((ax_h, pos[:, :, 1]), (ax_v, np.linalg.norm(vel, axis=2))):
                    n_t, med, _, q = stats.envelope(S, [0.025, 0.5, 0.975])
                    keep = n_t >= max(1, math.ceil(len(rr) / 2))
                    ax.plot(t[keep], q[keep, 1], color=colours[lab], lw=1.3)
                    if len(rr) >= 3:
                        ax.fill_between(t[keep], q[keep, 0], q[keep, 2], color=colours[lab], alpha=0.18, lw=0)
                drawn.append((lab, len(rr)))
            if not drawn:  # no kept run has the cargo's velocity
                plt.close(fig)
                return made
            ax_h.set_xlabel("t [s]")
            ax_h.set_ylabel(f"height of {b} [m]")
            ax_v.set_xlabel("t [s]")
            ax_v.set_ylabel(f"speed of {b} [m/s]")
            ax_h.set_title(f"Height of the cargo '{b}' by scenario")
            ax_v.set_title(f"Speed of the cargo '{b}' by scenario")
            ax_v.legend(handles=[plt.Line2D([], [], color=colours[lab], lw=2, label=f"{lab} ({k} kept)") for lab, k in drawn],
                        loc="upper right", fontsize=7)
            fig.tight_layout()
            made.append((save(fig, ctx.outdir, "fig10_scenario_envelopes.png"),
                         f"Envelopes of the cargo's height (Y) and speed |v| against time, by scenario, over the kept ok "
                         f"trajectories (--keep-trajectories): line the median, band 2.5–97.5 % (drawn for scenarios with "
                         f"3 or more kept runs), where at least half of the scenario's kept runs have a sample; the "
                         f"scenarios as in Figure 10a."))
    return made


FIGURES = [
    (1, "Trajectories of the mass centres", fig_trajectories),
    (2, "Attitude of the cargo", fig_attitude),
    (3, "Phase durations against test data", fig_phases),
    (4, "Key times against test data", fig_keytimes),
    (5, "Distributions of the key times", fig_distributions),
    (6, "Peak line force per line", fig_peak_forces),
    (7, "Landing scatter", fig_landing),
    (8, "Sensitivity of the key times to the inputs", fig_sensitivity),
    (9, "Convergence of mean and σ", fig_convergence),
    (10, "Failure scenarios: landing speed, peak loads and envelopes", fig_scenarios),
]
