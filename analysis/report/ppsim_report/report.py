"""ppsim report: the envelope report of a dispersion study (docs/report.md)."""
import argparse
import datetime
import glob
import math
import os
import re
import sys
import traceback
import warnings

import numpy as np

from . import calibration, figures, html, stats
from . import layout as L
from .errors import BadInput, Skip
from .study import Study
from .testdata import read_tests

USAGE = "make_report.py STUDY.h5 -o DIR [--tests CSV] [--cargo BODY] [--view PAGE] [--calibration CALIB.h5]"


def parse(argv):
    p = argparse.ArgumentParser(prog="ppsim report", description="The envelope report of a dispersion study: "
                                "DIR/report.html with PNG figures beside it (docs/report.md).")
    p.add_argument("study", help="the study file of ppsim mc")
    p.add_argument("-o", "--out", required=True, help="the report's directory (made if missing)")
    p.add_argument("--tests", help="drop-test data, CSV drop_id,event,time_s (data/hcads/README.md)")
    p.add_argument("--cargo", help="the body whose attitude and landing point are shown (default: the heaviest)")
    p.add_argument("--view", help="a page of `ppsim view` in DIR (its file name) to link as the 3-D view of run 0 "
                   "(ppsim report writes it when the study kept run 0's trajectory)")
    p.add_argument("--calibration", help="a calibration file of ppsim calibrate (docs/calibrate.md): its section")
    return p.parse_args(argv)


def unknown_events(events, study):
    """The test-data events that are neither a key time nor a phase ("phase:<name>") of the study: left out."""
    phases = {"phase:" + p["name"] for p in study.phases}
    return [e for e in events if e not in study.event_names and e not in phases]


def test_source(study, args):
    if args.tests:
        td = read_tests(args.tests)
        # The events of the file as written: add_phases adds each drop's "phase:<name>" durations, which are
        # compared (Figure 3), not left out.
        unknown = unknown_events(td.events(), study)
        origins = [e for j, e in enumerate(study.event_names) if study.n_ok
                   and np.all(study.key_time[study.ok, j] == 0.0)]
        td.add_phases(study.phases, origins)
        values = {}
        for q in [e for e in study.event_names] + ["phase:" + p["name"] for p in study.phases]:
            v = td.values(q)
            if v:
                values[q] = v
        return figures.TestSource(values, td.order, td.illustrative, f"from {args.tests}", unknown), td
    c = study.comparison
    cols = (L.COMPARISON_QUANTITY, L.COMPARISON_DROP_ID, L.COMPARISON_TEST_VALUE)
    if c and all(k in c["columns"] for k in cols):
        values, drops = {}, []
        for q, d, v in zip(*(c["columns"][k] for k in cols)):
            if math.isfinite(float(v)):
                values.setdefault(q, []).append((d, float(v)))
                if d not in drops:
                    drops.append(d)
        illus = c["attrs"].get(L.COMPARISON_ILLUSTRATIVE, "") == L.TRUE
        origin = f"from /{L.COMPARISON} of the study file ({c['attrs'].get(L.COMPARISON_TESTS_PATH, 'test data')})"
        return figures.TestSource(values, drops, illus, origin), None
    return None, None


def comparison_rows(study, tests):
    """The comparison computed here from the test data (when the file has no /comparison)."""
    rows = []
    outside = 0
    lv = study.quantile_levels
    for d in tests.drops:
        for q in tests.quantities():
            for dd, x in tests.values(q):
                if dd != d:
                    continue
                if q.startswith("phase:"):
                    name = q[6:]
                    j = [p["name"] for p in study.phases].index(name)
                    v = study.ok_column(study.phase_duration[:, j])
                    st = study.stats_phases.get(name) or stats.summary(v, lv)
                else:
                    j = study.event_names.index(q)
                    v = study.ok_column(study.key_time[:, j])
                    st = study.stats_keytimes.get(q) or stats.summary(v, lv)
                m, s = st["mean"], st["std"]
                z = (x - m) / s if s and math.isfinite(s) and s > 0 else math.nan
                ql, qh = st["quantiles"][0], st["quantiles"][-1]
                in3 = math.isfinite(m) and math.isfinite(s) and m - 3 * s <= x <= m + 3 * s
                inq = math.isfinite(ql) and ql <= x <= qh
                inm = math.isfinite(st["min"]) and st["min"] <= x <= st["max"]
                outside += 0 if inq else 1
                rows.append([q, d, html.num(x), html.num(m), html.num(s, 4), html.num(z, 3),
                             html.num(stats.percentile_rank(v, x), 3), html.num(m - 3 * s), html.num(m + 3 * s),
                             html.num(ql), html.num(qh), html.num(st["min"]), html.num(st["max"])]
                            + [("inside", "in") if f else ("<b>outside</b>", "out") for f in (in3, inq, inm)])
    return rows, outside


def file_comparison_rows(c):
    cols = c["columns"]
    n = len(cols.get(L.COMPARISON_QUANTITY, []))
    rows = []
    for i in range(n):
        r = [cols[L.COMPARISON_QUANTITY][i], cols.get(L.COMPARISON_DROP_ID, [""] * n)[i]]
        for k in (L.COMPARISON_TEST_VALUE, L.COMPARISON_MEAN, L.COMPARISON_STD, L.COMPARISON_Z, L.COMPARISON_PERCENTILE,
                  L.COMPARISON_LO3_SIGMA, L.COMPARISON_HI3_SIGMA, L.COMPARISON_QUANTILE_LO, L.COMPARISON_QUANTILE_HI,
                  L.COMPARISON_MIN, L.COMPARISON_MAX):
            r.append(html.num(cols[k][i]) if k in cols else "–")
        for k in (L.COMPARISON_INSIDE3_SIGMA, L.COMPARISON_INSIDE_QUANTILES, L.COMPARISON_INSIDE_MIN_MAX):
            if k in cols:
                r.append(("inside", "in") if int(cols[k][i]) == 1 else ("<b>outside</b>", "out"))
            else:
                r.append("–")
        rows.append(r)
    return rows


def requirement_parts(req):
    """The /statistics/requirements table (docs/dispersions.md, "Requirements")."""
    if not req:
        return ["<p>The dispersion file has no [[requirement]] tables.</p>"]
    rows = []
    for i, name in enumerate(req[L.REQUIREMENT_NAME]):
        col = lambda k: req[k][i] if k in req else math.nan  # noqa: E731
        verdict = req[L.REQUIREMENT_VERDICT][i]
        prob = col(L.REQUIREMENT_PROBABILITY)
        needed = col(L.REQUIREMENT_RUNS_NEEDED)
        rows.append([name, req[L.REQUIREMENT_BOUND][i],
                     f"{int(col(L.REQUIREMENT_VIOLATIONS))} of {int(col(L.REQUIREMENT_RUNS))} "
                     f"({int(col(L.REQUIREMENT_OUTSIDE))} outside, {int(col(L.REQUIREMENT_FAILED))} failed, "
                     f"{int(col(L.REQUIREMENT_NOT_REACHED))} not reached)",
                     html.num(col(L.REQUIREMENT_ESTIMATE), 3),
                     f"{html.num(col(L.REQUIREMENT_CI_LOW), 3)} – {html.num(col(L.REQUIREMENT_CI_HIGH), 3)}",
                     "hard bound" if not math.isfinite(prob) else f"≥ {prob:g} at {100 * col(L.REQUIREMENT_CONFIDENCE):g} %",
                     html.num(col(L.REQUIREMENT_UPPER), 3),
                     (f"<b>{html.esc(verdict)}</b>", "out") if verdict == "NOT MET" else verdict,
                     (html.num(needed, 6) if math.isfinite(needed) else "never at this rate") if needed else "–"])
    return ["<p>Per requirement of the dispersion file, over the runs it counts: failed runs, and ok runs that "
            "did not reach its quantity, are violations unless the requirement excludes them. P(violation): the "
            "violations over the runs; the interval: two-sided Clopper–Pearson (exact binomial) at the requirement's "
            "confidence. Met when the one-sided upper bound at that confidence is at most 1 − probability, NOT MET "
            "when the one-sided lower bound is above it, otherwise not enough runs (with the runs that would decide "
            "it at the observed rate). A requirement without a probability is a hard bound: met only if no run "
            "violates it.</p>",
            html.table(["requirement", "bound", "violations", "P(violation)", "interval", "required P(meet)",
                        "upper bound", "verdict", "runs needed"], rows, left=3)]


def failure_rows(study):
    groups = {}
    for r in np.flatnonzero(study.code == 2):
        reason = study.reason[r] or "(no reason recorded)"
        kind = re.sub(r"[-+]?\d+(\.\d+)?([eE][-+]?\d+)?", "#", reason)
        g = groups.setdefault(kind, [0, [], reason])
        g[0] += 1
        g[1].append(int(r))
    rows = []
    for kind, (count, runs, example) in sorted(groups.items(), key=lambda kv: -kv[1][0]):
        shown = ", ".join(map(str, runs[:20])) + (" …" if len(runs) > 20 else "")
        rows.append([kind, count, shown, example])
    return rows


def scenario_parts(ctx):
    """The table of the scenarios (Study.scenarios): runs, share, and per quantity of Figure 10 the mean and max."""
    s = ctx.s
    names, order = s.scenarios()
    if not order:
        return ["<p>The study disperses no choice (bernoulli or categorical), so it has one scenario.</p>"]
    names = np.asarray(names, dtype=object)
    quantities = figures.scenario_quantities(ctx)
    rows = []
    for lab, cnt in order:
        sel = s.ok & (names == lab)
        row = [lab, str(cnt), html.num(100.0 * cnt / max(1, s.n_ok), 3)]
        for _, _, v in quantities:
            x = stats.finite(np.asarray(v, float)[sel])
            row.append(f"{html.num(x.mean(), 4)} / {html.num(x.max(), 4)}" if x.size else "–")
        rows.append(row)
    failed = {}
    for r in range(s.N):
        if s.code[r] == L.RUN_FAILED:
            failed[names[r]] = failed.get(names[r], 0) + 1
    head = ["scenario", "ok runs", "share [%]"] + [f"{t} [{u}] mean / max" for t, u, _ in quantities]
    out = [f"<p>A run's scenario is the set of its choices that are off their nominal value (Figure 10; "
           f"docs/report.md). Over the {s.n_ok} ok runs:</p>", html.table(head, rows, left=1)]
    if failed:
        out.append("<p class=\"small\">Failed runs by scenario (left out above): "
                   + html.esc("; ".join(f"{k}: {v}" for k, v in sorted(failed.items()))) + ".</p>")
    return out


def build(args):
    s = Study(args.study)
    try:
        return _build(s, args)
    finally:
        s.close()


def _build(s, args):
    outdir = args.out
    if os.path.exists(outdir) and not os.path.isdir(outdir):
        raise BadInput(f"-o {outdir}: expected a directory, found a file")
    tests, td = test_source(s, args)
    calib_html = calibration.section(args.calibration) if args.calibration else None
    ctx = figures.Context(s, tests, None, outdir)
    ctx.cargo, ctx.cargo_how = figures.choose_cargo(s, args.cargo)
    try:
        os.makedirs(outdir, exist_ok=True)
    except OSError as e:
        raise BadInput(f"-o {outdir}: cannot make the directory ({e.strerror})")
    made, skipped, errors = [], [], []
    for number, fig_title, fn in figures.FIGURES:
        try:
            made.append((number, fig_title, fn(ctx)))
        except Skip as e:
            skipped.append((number, fig_title, str(e)))
        except BadInput:
            raise
        except OSError as e:  # h5py: a kept trajectory failing its checksum (the tables were verified on opening)
            raise BadInput(f"{args.study}: damaged: cannot read a kept trajectory for figure {number} ({e})")
        except Exception as e:  # a bug: the report still gets written, with the error in place of the figure
            if os.environ.get("PPSIM_REPORT_DEBUG"):
                traceback.print_exc()
            figures.plt.close("all")
            errors.append((number, fig_title, f"{type(e).__name__}: {e}"))
            print(f"ppsim report: warning: figure {number} ({fig_title}) could not be made: internal error "
                  f"{type(e).__name__}: {e}", file=sys.stderr)

    meta = s.meta
    parts = []
    title = f"Dispersion study report: {meta.get(L.META_CONFIG_PATH, os.path.basename(s.path))}"
    parts.append(f"<h1>{html.esc(title)}</h1>")
    parts.append(f"<p class=\"small\">Made {datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%dT%H:%M:%SZ')} "
                 f"by <code>ppsim report</code> from <code>{html.esc(s.path)}</code>; "
                 f"the figures and statistics are described in docs/report.md.</p>")
    if tests is not None and tests.illustrative:
        parts.append("<div class=\"banner\">The test data in this report are ILLUSTRATIVE, NOT MEASUREMENTS "
                     f"({html.esc(tests.origin)}). Agreement or disagreement with them says nothing about the "
                     "model's validity.</div>")
    if td is not None and td.header:
        parts.append("<p class=\"small\">Header of the test data: " + html.esc(td.header).replace("\n", "<br>") + "</p>")
    warn = []
    if not s.complete:
        warn.append("The study is not complete (/meta complete is not \"true\"): it was interrupted, or is still "
                    "running. Figures and tables cover the runs finished so far; finish it with "
                    "<code>ppsim mc … --resume</code>.")
    if not s.has_statistics:
        warn.append("The file has no /statistics: the statistics below are computed here from the runs' rows.")
    if s.n_not_run:
        warn.append(f"{s.n_not_run} of the {s.N} runs have not run.")
    if s.n_ok == 0:
        warn.append("No run is ok: there is nothing to plot.")
    if tests is not None and tests.unknown:
        warn.append("Test-data events that are not key times of this study (left out): "
                    + html.esc(", ".join(tests.unknown)) + ".")
    for w in warn:
        parts.append(f"<div class=\"warn\">{w}</div>")

    info = [["model config", meta.get(L.META_CONFIG_PATH, "–")], ["dispersions", meta.get(L.META_DISPERSION_PATH, "–")],
            ["runs", f"{s.N}: {s.n_ok} ok, {s.n_failed} failed" + (f", {s.n_not_run} not run" if s.n_not_run else "")],
            ["seed", meta.get(L.META_SEED_TEXT, meta.get(L.META_SEED, "–"))], ["sampling", meta.get(L.META_SAMPLING, "–")],
            ["nominal run 0", meta.get(L.META_NOMINAL_RUN, "–")],
            ["kept trajectories", f"{len(s.kept_runs)} ({len(s.kept_ok_runs)} ok)"],
            ["dispersed inputs", str(len(s.input_names))], ["key times (events)", str(len(s.event_names))],
            ["phases", str(len(s.phases))],
            ["cargo body", f"{ctx.cargo or '–'} ({ctx.cargo_how})"],
            ["ppsim version", meta.get(L.META_PPSIM_VERSION, "–")],
            ["created / finished (UTC)", f"{meta.get(L.META_CREATED, '–')} / {meta.get(L.META_FINISHED, '–')}"]]
    parts.append("<h2>The study</h2>")
    parts.append(html.table(None, info, left=2))
    view = getattr(args, "view", None)
    if view and os.path.isfile(os.path.join(outdir, view)):
        parts.append(f"<p id=\"view\"><a href=\"{html.esc(view)}\">The nominal run (run 0) in 3-D</a>: bodies, canopies, "
                     "lines coloured by tension, key times on a timeline (<code>ppsim view</code>, docs/view.md).</p>")

    parts.append("<h2 id=\"requirements\">Requirements</h2>")
    parts.extend(requirement_parts(s.requirements))

    parts.append("<h2>Contents</h2><ul>")
    for number, fig_title, _ in figures.FIGURES:
        parts.append(f"<li><a href=\"#fig{number}\">Figure {number}: {html.esc(fig_title)}</a></li>")
    parts.append("</ul><ul><li><a href=\"#keytimes\">Key-time statistics</a></li><li><a href=\"#phases\">Phase "
                 "statistics</a></li><li><a href=\"#comparison\">Comparison with the test data</a></li>"
                 "<li><a href=\"#failures\">Failed runs</a></li><li><a href=\"#scenarios\">Failure scenarios</a></li><li><a href=\"#requirements\">Requirements</a></li><li><a href=\"#inputs\">Dispersed inputs</a></li>"
                 + ("<li><a href=\"#calibration\">Calibration</a></li>" if calib_html else "") + "</ul>")

    parts.append("<h2>Figures</h2>")
    by_number = {m[0]: m for m in made}
    skip_by = {k[0]: k for k in skipped + errors}
    for number, fig_title, _ in figures.FIGURES:
        parts.append(f"<h3 id=\"fig{number}\">Figure {number}: {html.esc(fig_title)}</h3>")
        if number in by_number:
            images = by_number[number][2]
            for k, (name, caption) in enumerate(images):
                label = f"{number}{'abcdefgh'[k]}" if len(images) > 1 else f"{number}"
                parts.append(f"<figure><img src=\"{html.esc(name)}\" alt=\"Figure {label}: {html.esc(fig_title)}\">"
                             f"<figcaption><b>Figure {label}.</b> {caption}</figcaption></figure>")
        else:
            _, _, why = skip_by[number]
            kind = "internal error, please report: " if number in [e[0] for e in errors] else ""
            parts.append(f"<p class=\"skipped\">Not made: {kind}{html.esc(why)}.</p>")

    lv = s.quantile_levels
    qhead = [f"q {100 * l:g} %" for l in lv]
    head = ["", "n", "mean", "σ", "SE(mean)"] + qhead + ["min", "max"]
    parts.append("<h2 id=\"keytimes\">Key-time statistics [s]</h2>")
    if s.event_names:
        src = ("/statistics/keytimes of the file" if s.stats_keytimes else "computed here from /keytimes/time")
        parts.append(f"<p>Over the {s.n_ok} ok runs, each over the runs that reached it (n); std divides by n − 1; "
                     f"quantiles by linear interpolation between order statistics; source: {src}.</p>")
        rows = html.stats_rows(s.event_names, s.stats_keytimes,
                               lambda e: s.ok_column(s.key_time[:, s.event_names.index(e)]), lv, stats.summary)
        parts.append(html.table(head, rows))
        if s.stats_keytimes:
            ci_rows = []
            for e in s.event_names:
                st = s.stats_keytimes.get(e)
                if st is None:
                    continue
                ci_rows.append([e] + [f"{html.num(a, 5)} – {html.num(b, 5)}" for a, b in st["quantile_ci"]])
            parts.append("<p class=\"small\">Bootstrap 95 % intervals of the quantiles (/statistics quantile_ci):</p>")
            parts.append(html.table([""] + qhead, ci_rows))
    else:
        parts.append("<p>The model has no events, so the study has no key times.</p>")

    parts.append("<h2 id=\"phases\">Phase statistics [s]</h2>")
    if s.phases:
        names = [p["name"] for p in s.phases]
        rows = html.stats_rows(names, s.stats_phases, lambda n: s.ok_column(s.phase_duration[:, names.index(n)]), lv,
                               stats.summary)
        parts.append(html.table(head, rows))
    else:
        parts.append("<p>The study has no phases (no /phases group).</p>")

    parts.append("<h2 id=\"comparison\">Comparison with the test data</h2>")
    chead = ["quantity", "drop", "test [s]", "mean", "σ", "z", "percentile [%]", "mean − 3σ", "mean + 3σ",
             f"q {100 * lv[0]:g} %", f"q {100 * lv[-1]:g} %", "min", "max", "in ±3σ", "in quantiles", "in min–max"]
    if s.comparison is not None:
        a = s.comparison["attrs"]
        parts.append(f"<p>From /comparison in the study file (written by <code>ppsim compare</code>, "
                     f"{html.esc(a.get(L.COMPARISON_CREATED, ''))}; test data "
                     f"{html.esc(a.get(L.COMPARISON_TESTS_PATH, '?'))}): verdict "
                     f"<b>{html.esc(a.get(L.COMPARISON_VERDICT, '?'))}</b> against the "
                     f"{html.esc(a.get(L.COMPARISON_ENVELOPE, 'quantile'))} envelope.</p>")
        if a.get(L.COMPARISON_ILLUSTRATIVE, "") == L.TRUE:
            parts.append("<p class=\"out\">ILLUSTRATIVE test data, not measurements.</p>")
        parts.append(html.table(chead, file_comparison_rows(s.comparison), left=2))
    elif tests is not None:
        rows, outside = comparison_rows(s, tests)
        verdict = "all inside" if outside == 0 else f"{outside} outside"
        parts.append(f"<p>The file has no /comparison (<code>ppsim compare</code> writes one); computed here from "
                     f"{html.esc(tests.origin[5:])}: verdict <b>{verdict}</b> against the quantile "
                     f"{100 * lv[0]:g}–{100 * lv[-1]:g} % envelope. z = (test − mean)/σ; percentile: the share of ok "
                     f"runs below the test value (ties count half).</p>")
        if tests.illustrative:
            parts.append("<p class=\"out\">ILLUSTRATIVE test data, not measurements.</p>")
        parts.append(html.table(chead, rows, left=2) if rows else "<p>No test value matches a key time or phase.</p>")
    else:
        parts.append("<p>No test data (give <code>--tests CSV</code>, or run <code>ppsim compare</code> first).</p>")

    parts.append("<h2 id=\"failures\">Failed runs</h2>")
    frows = failure_rows(s)
    if frows:
        parts.append(f"<p>{s.n_failed} of the {s.N} runs failed; they are left out of every statistic and figure. "
                     f"Grouped by reason, numbers shown as #:</p>")
        parts.append(html.table(["reason", "runs", "run indices", "example"], frows, left=1))
    else:
        parts.append(f"<p>No run failed ({s.n_ok} ok of {s.N}).</p>")

    parts.append("<h2 id=\"scenarios\">Failure scenarios</h2>")
    parts.extend(scenario_parts(ctx))

    parts.append("<h2 id=\"inputs\">Dispersed inputs</h2>")
    if s.input_names:
        short = figures.short_input_names(s.input_names)
        irows = []
        for j, n in enumerate(s.input_names):
            v = stats.finite(s.inputs[s.ok, j])
            irows.append([short[j], n, s.input_units[j], s.input_distributions[j] if j < len(s.input_distributions) else "",
                          html.num(s.input_config_values[j]) if j < len(s.input_config_values) else "–",
                          html.num(v.mean() if v.size else math.nan), html.num(v.min() if v.size else math.nan),
                          html.num(v.max() if v.size else math.nan)])
        parts.append(html.table(["short name (Fig. 8)", "parameter", "unit", "distribution", "config value",
                                 "mean (ok runs)", "min", "max"], irows, left=4))
    else:
        parts.append("<p>No dispersed inputs.</p>")

    if calib_html:
        parts.append(calib_html)

    page = html.page(title, parts)
    path = os.path.join(outdir, "report.html")
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(page)
    os.replace(tmp, path)
    written = {name for m in made for name, _ in m[2]}
    for old in glob.glob(os.path.join(outdir, "fig[0-9]*_*.png")):
        if os.path.basename(old) not in written:
            os.remove(old)  # a figure of an earlier report that this study does not have
    print(f"  {len(made)} figures" + (f"; not made: " + ", ".join(f"{k[0]} ({k[2]})" for k in skipped + errors)
                                      if skipped or errors else ""))
    return 0


def main(argv=None):
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    args = parse(sys.argv[1:] if argv is None else argv)
    try:
        return build(args)
    except BadInput as e:
        print(f"ppsim report: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except Exception as e:
        if os.environ.get("PPSIM_REPORT_DEBUG"):
            traceback.print_exc()
        print(f"ppsim report: internal error: {type(e).__name__}: {e} (PPSIM_REPORT_DEBUG=1 shows where)", file=sys.stderr)
        return 1
