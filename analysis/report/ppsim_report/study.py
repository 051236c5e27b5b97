"""Reads a study file of `ppsim mc` (docs/output.md, "Output of ppsim mc") into numpy arrays."""
import json
import math
import os

import numpy as np

from . import layout as L
from .errors import BadInput

try:
    import tomllib  # Python >= 3.11
except ImportError:  # pragma: no cover
    tomllib = None

QUANTILE_LEVELS = np.array([0.00135, 0.025, 0.5, 0.975, 0.99865])


def _str(v):
    if isinstance(v, bytes):
        return v.decode("utf-8", "replace")
    if isinstance(v, np.ndarray) and v.shape == ():
        return _str(v[()])
    return str(v)


def _strings(ds):
    return [_str(x) for x in ds[()].tolist()] if ds.shape != () else [_str(ds[()])]


def _attr(obj, name, default=""):
    return _str(obj.attrs[name]) if name in obj.attrs else default


def _units(f, path, n):
    if path in f:
        u = _strings(f[path])
        return u + [""] * (n - len(u))
    return [""] * n


def _verify_readable(f, path):
    """Reads every dataset and attribute outside /trajectories once, so that a damaged one (a chunk failing its
    Fletcher32 checksum, docs/output.md) is bad input naming it, not a number averaged in or a crash later."""
    bad = []

    def visit(name, obj):
        if bad or name.split("/")[0] == L.TRAJECTORIES:
            return
        try:
            for key in obj.attrs:
                obj.attrs[key]
            if hasattr(obj, "shape") and obj.size:
                obj[()]
        except OSError as e:
            bad.append((name, e))

    try:
        f.visititems(visit)
    except (OSError, RuntimeError) as e:  # h5py's visit raises RuntimeError for a header failing its checksum
        bad.append(("", e))
    if bad:
        name, e = bad[0]
        raise BadInput(f"{path}: damaged: cannot read /{name} ({e}); the file is not usable as it is")


def short_path(path):
    """'stage[descent].parachute[main*].failure' -> 'parachute[main*].failure': the last two segments."""
    parts = path.split(".")
    return ".".join(parts[-2:]) if len(parts) > 2 else path


class Study:
    """Everything the report needs, read at once; the file stays open for the envelopes and trajectories."""

    def __init__(self, path):
        import h5py

        self.path = path
        if not os.path.exists(path):
            raise BadInput(f"{path}: no such file")
        if os.path.isdir(path):
            raise BadInput(f"{path}: expected a study file (HDF5), found a directory")
        try:
            ok = h5py.is_hdf5(path)
        except OSError:
            ok = False
        if not ok:
            raise BadInput(f"{path}: expected a study file of ppsim mc, found a file that is not HDF5")
        try:
            self.f = h5py.File(path, "r")
        except OSError as e:
            raise BadInput(f"{path}: HDF5 cannot open it ({e})")
        f = self.f
        if L.META not in f or _attr(f[L.META], L.META_KIND) != L.STUDY_KIND:
            run = L.RUN_STATUS in f and f"{L.TRAJECTORIES}/0" in f
            what = "the output of ppsim run (one run)" if run else "another kind of HDF5 file"
            raise BadInput(f"{path}: expected a dispersion study (made by ppsim mc), found {what}"
                           f" (no /{L.META} {L.META_KIND} = \"{L.STUDY_KIND}\")")
        lacking = [d for d in L.STUDY_DATASETS if d not in f]
        if lacking:
            raise BadInput(f"{path}: expected a dispersion study (made by ppsim mc), found a damaged study without /{lacking[0]}")
        _verify_readable(f, path)
        try:
            self._read()
        except (KeyError, ValueError, TypeError, IndexError) as e:
            raise BadInput(f"{path}: a damaged or unknown study file layout ({type(e).__name__}: {e})")
        except OSError as e:  # h5py: a chunk that fails its checksum, or a damaged object
            raise BadInput(f"{path}: damaged: cannot read it ({e})")

    def close(self):
        self.f.close()

    def _read(self):
        f = self.f
        self.meta = {k: _str(v) for k, v in f[L.META].attrs.items()}
        self.code = np.asarray(f[L.STATUS_CODE][()], dtype=int).reshape(-1)
        N = self.code.size
        self.N = N
        self.reason = _strings(f[L.STATUS_REASON]) if L.STATUS_REASON in f else [""] * N
        self.ok = self.code == L.RUN_OK
        self.ok_runs = np.flatnonzero(self.ok)
        self.n_ok = int(self.ok.sum())
        self.n_failed = int((self.code == L.RUN_FAILED).sum())
        self.n_not_run = N - self.n_ok - self.n_failed
        self.complete = self.meta.get(L.META_COMPLETE, "") == L.TRUE
        self.nominal_run = self.meta.get(L.META_NOMINAL_RUN, "") == L.TRUE

        def table(names_path, units_path, values_path):
            if names_path not in f:
                return [], [], np.zeros((N, 0))
            names = _strings(f[names_path])
            units = _units(f, units_path, len(names))
            if values_path in f:
                v = np.asarray(f[values_path][()], dtype=float).reshape(N, -1)[:, : len(names)]
            else:
                v = np.full((N, len(names)), math.nan)
            return names, units, v

        self.input_names, self.input_units, self.inputs = table(L.INPUT_NAMES, L.INPUT_UNITS, L.INPUT_VALUES)
        P = len(self.input_names)
        self.input_distributions = _strings(f[L.INPUT_DISTRIBUTIONS]) if L.INPUT_DISTRIBUTIONS in f else [""] * P
        self.input_config_values = (np.asarray(f[L.INPUT_CONFIG_VALUES][()], dtype=float).reshape(-1)
                                    if L.INPUT_CONFIG_VALUES in f else np.full(P, math.nan))
        self.input_paths = _strings(f[L.INPUT_PATHS]) if L.INPUT_PATHS in f else list(self.input_names)
        # The choices (bernoulli, categorical): the labels their numbers stand for, and the nominal values.
        self.input_labels = [[] for _ in range(P)]
        if L.INPUT_LABELS in f:
            for j, text in enumerate(_strings(f[L.INPUT_LABELS])[:P]):
                self.input_labels[j] = json.loads(text) if text else []
        self.input_nominal = (np.asarray(f[L.INPUT_NOMINAL_VALUES][()], dtype=float).reshape(-1)
                              if L.INPUT_NOMINAL_VALUES in f else np.full(P, math.nan))
        self.output_names, self.output_units, self.outputs = table(L.OUTPUT_NAMES, L.OUTPUT_UNITS, L.OUTPUT_VALUES)

        self.event_names = _strings(f[L.KEY_TIME_NAMES]) if L.KEY_TIME_NAMES in f else []
        E = len(self.event_names)
        if E and L.KEY_TIME_TIME in f:
            self.key_time = np.asarray(f[L.KEY_TIME_TIME][()], dtype=float).reshape(N, -1)[:, :E]
        else:
            self.key_time = np.full((N, E), math.nan)
        if E and L.KEY_TIME_POSITION in f:
            self.key_position = np.asarray(f[L.KEY_TIME_POSITION][()], dtype=float).reshape(N, -1, 3)[:, :E]
        else:
            self.key_position = np.full((N, E, 3), math.nan)

        # /phases (the lead's layout contract): definitions, and per-run durations once the statistics exist.
        self.phases = []
        self.phase_duration = np.zeros((N, 0))
        if L.PHASE_NAMES in f:
            names = _strings(f[L.PHASE_NAMES])
            col = lambda k, d: _strings(f[k]) if k in f else [d] * len(names)  # noqa: E731
            starts, ends = col(L.PHASE_START, ""), col(L.PHASE_END, "")
            sp, ep = col(L.PHASE_START_PICK, L.PICK_FIRST), col(L.PHASE_END_PICK, L.PICK_FIRST)
            for i, n in enumerate(names):
                self.phases.append({"name": n, "start": [s for s in starts[i].split(",") if s],
                                    "end": [s for s in ends[i].split(",") if s], "start_pick": sp[i], "end_pick": ep[i]})
            if L.PHASE_DURATION in f and f[L.PHASE_DURATION].size == N * len(names):
                self.phase_duration = np.asarray(f[L.PHASE_DURATION][()], dtype=float).reshape(N, len(names))
            else:
                self.phase_duration = self._phase_durations_from_keytimes()

        self.has_statistics = L.STATISTICS in f
        self.quantile_levels = (np.asarray(f[L.STATISTICS_QUANTILE_LEVELS][()], dtype=float)
                                if L.STATISTICS_QUANTILE_LEVELS in f else QUANTILE_LEVELS)
        self.stats_keytimes = self._read_stats(L.STATISTICS_KEY_TIMES, self.event_names)
        self.stats_phases = self._read_stats(L.STATISTICS_PHASES, [p["name"] for p in self.phases])
        self.stats_outputs = self._read_stats(L.STATISTICS_OUTPUTS, self.output_names)
        self.has_envelopes = f"{L.STATISTICS_ENVELOPES}/{L.ENVELOPE_TIME}" in f
        self.kept_runs = []
        if L.TRAJECTORIES in f:
            for k in f[L.TRAJECTORIES].keys():
                if k.isdigit() and int(k) < N and L.TRAJECTORY_TIME in f[L.TRAJECTORIES][k]:
                    self.kept_runs.append(int(k))
        self.kept_runs.sort()
        self.kept_ok_runs = [r for r in self.kept_runs if self.ok[r]]
        self.comparison = self._read_comparison()
        self.requirements = self._read_columns(L.STATISTICS_REQUIREMENTS)
        self.sobol = self._read_sobol()
        self.config = None
        if tomllib is not None and self.meta.get(L.META_CONFIG_TEXT):
            try:
                self.config = tomllib.loads(self.meta[L.META_CONFIG_TEXT])
            except Exception:  # an unreadable config only loses the body masses
                self.config = None

    def _phase_durations_from_keytimes(self):
        from .testdata import phase_duration

        idx = {e: i for i, e in enumerate(self.event_names)}
        out = np.full((self.N, len(self.phases)), math.nan)
        for r in range(self.N):
            tf = lambda e: self.key_time[r, idx[e]] if e in idx else math.nan  # noqa: E731
            for j, ph in enumerate(self.phases):
                out[r, j] = phase_duration(ph, tf)
        return out

    def _read_stats(self, group, names):
        out = {}
        if group not in self.f:
            return out
        g = self.f[group]
        for n in names:
            if n not in g:
                continue
            s = g[n]
            # The summary dict (keys as stats.summary makes them) from the file's summary members.
            d = {}
            for k, member in (("n", L.SUMMARY_N), ("mean", L.SUMMARY_MEAN), ("std", L.SUMMARY_STD), ("min", L.SUMMARY_MIN),
                              ("max", L.SUMMARY_MAX), ("se_mean", L.SUMMARY_SE_MEAN), ("se_std", L.SUMMARY_SE_STD)):
                d[k] = float(s[member][()]) if member in s else math.nan
            d["quantiles"] = (np.asarray(s[L.SUMMARY_QUANTILES][()], dtype=float) if L.SUMMARY_QUANTILES in s
                              else np.full(5, math.nan))
            d["quantile_ci"] = (np.asarray(s[L.SUMMARY_QUANTILE_CI][()], dtype=float) if L.SUMMARY_QUANTILE_CI in s
                                else np.full((5, 2), math.nan))
            out[n] = d
        return out

    def _read_columns(self, group):
        """{column: list or array} of a group of [R] datasets (/statistics/requirements), or None."""
        if group not in self.f:
            return None
        out = {}
        for k, ds in self.f[group].items():
            if hasattr(ds, "shape"):
                out[k] = _strings(ds) if ds.dtype.kind in "OSU" else np.asarray(ds[()], dtype=float).reshape(-1)
        return out

    def _read_sobol(self):
        """/statistics/sobol (saltelli sampling): parameters [P], quantities [Q], first/total [Q, P], *_ci [Q, P, 2]."""
        if L.STATISTICS_SOBOL not in self.f:
            return None
        g = self.f[L.STATISTICS_SOBOL]
        d = {"parameters": _strings(g[L.SOBOL_PARAMETERS]), "quantities": _strings(g[L.SOBOL_QUANTITIES]),
             "base_rows": int(g.attrs.get(L.SOBOL_BASE_ROWS, 0)),
             "confidence": float(g.attrs.get(L.STATISTICS_BOOTSTRAP_CONFIDENCE, 0.95))}
        Q, P = len(d["quantities"]), len(d["parameters"])
        for k in (L.SOBOL_BLOCKS, L.SOBOL_FIRST, L.SOBOL_TOTAL, L.SOBOL_FIRST_CI, L.SOBOL_TOTAL_CI):
            shape = {L.SOBOL_BLOCKS: (Q,), L.SOBOL_FIRST: (Q, P), L.SOBOL_TOTAL: (Q, P)}.get(k, (Q, P, 2))
            d[k] = np.asarray(g[k][()], dtype=float).reshape(shape)
        return d

    def _read_comparison(self):
        if L.COMPARISON not in self.f:
            return None
        g = self.f[L.COMPARISON]
        c = {"attrs": {k: _str(v) for k, v in g.attrs.items()}, "columns": {}, "units": {}}
        for k in g.keys():
            ds = g[k]
            if not hasattr(ds, "shape"):
                continue
            if ds.dtype.kind in "OSU":
                c["columns"][k] = _strings(ds)
            else:
                c["columns"][k] = np.asarray(ds[()]).reshape(-1)
            c["units"][k] = _attr(ds, L.UNITS)
        return c

    # --- derived -------------------------------------------------------------------------------------
    def ok_column(self, values):
        return np.asarray(values, dtype=float)[self.ok]

    def body_masses(self):
        """{body: mass [kg]} from the model config in /meta config_text (every stage), when readable."""
        out = {}
        cfg = self.config
        if not isinstance(cfg, dict):
            return out

        def bodies(tbl):
            for b in tbl.get("body", []) if isinstance(tbl.get("body", []), list) else []:
                if isinstance(b, dict) and isinstance(b.get("name"), str) and isinstance(b.get("mass"), (int, float)):
                    out[b["name"]] = max(out.get(b["name"], 0.0), float(b["mass"]))

        bodies(cfg)
        for st in cfg.get("stage", []) if isinstance(cfg.get("stage", []), list) else []:
            if isinstance(st, dict):
                bodies(st)
        return out

    def body_order(self):
        """Body names in the order the model config gives them (top-level, then stage by stage)."""
        out = []
        cfg = self.config if isinstance(self.config, dict) else {}
        tables = [cfg] + [st for st in cfg.get("stage", []) if isinstance(st, dict)] if isinstance(cfg.get("stage", []), list) else [cfg]
        for tbl in tables:
            for b in tbl.get("body", []) if isinstance(tbl.get("body", []), list) else []:
                if isinstance(b, dict) and isinstance(b.get("name"), str) and b["name"] not in out:
                    out.append(b["name"])
        return out

    def envelope_bodies(self):
        bodies = f"{L.STATISTICS_ENVELOPES}/{L.BODIES}"
        if not self.has_envelopes or bodies not in self.f:
            return []
        return list(self.f[bodies].keys())

    def trajectory_bodies(self):
        if not self.kept_runs:
            return []
        g = self.f[f"{L.TRAJECTORIES}/{self.kept_runs[0]}"]
        return list(g[L.BODIES].keys()) if L.BODIES in g else []

    def line_names(self):
        """Lines with a peak-tension output column."""
        return [n[: -len(".peak_tension")] for n in self.output_names if n.endswith(".peak_tension")]

    def output(self, name):
        if name in self.output_names:
            return self.outputs[:, self.output_names.index(name)]
        return None

    def landing_event(self):
        """The event whose name says landing (or touchdown / ground) and that has a position in some ok run."""
        for e in self.event_names:
            low = e.lower()
            if "land" in low or "touchdown" in low or "ground" in low or "impact" in low:
                j = self.event_names.index(e)
                if np.isfinite(self.key_position[self.ok, j, 0]).any():
                    return e
        return None

    # --- scenarios: the runs' choices off their nominal values (docs/report.md, "Failure scenarios") -----
    def choice_columns(self):
        """The columns of /inputs that are choices (they have labels) with a known nominal value."""
        return [j for j, lab in enumerate(self.input_labels) if lab and math.isfinite(self.input_nominal[j])]

    def scenarios(self):
        """(names, order): names[r] is run r's scenario, order the scenario names with their run counts over the ok
        runs, most frequent first (the all-nominal one first). A run's scenario is the set of its choices that are
        off their nominal value, each written '<path as in the dispersion file> = <label>' (a wildcard path counts
        its matches: '1 × stage[descent].parachute[main*].failure = no_inflation'); runs with two or more such
        choices make one scenario 'two or more off-nominal choices'. Empty when the study has no choice."""
        cols = self.choice_columns()
        if not cols:
            return [], []
        nominal_text = ", ".join(sorted({f"{short_path(self.input_paths[j])} = {self.label(j, self.input_nominal[j])}"
                                         for j in cols}))
        names = []
        for r in range(self.N):
            off = {}
            for j in cols:
                v = self.inputs[r, j]
                if math.isfinite(v) and v != self.input_nominal[j]:
                    key = f"{self.input_paths[j]} = {self.label(j, v)}"
                    off[key] = off.get(key, 0) + 1
            if not off:
                names.append(f"all nominal ({nominal_text})")
            elif sum(off.values()) == 1:
                names.append("1 × " + next(iter(off)))
            else:
                names.append("two or more off-nominal choices")
        counts = {}
        for r in self.ok_runs:
            counts[names[r]] = counts.get(names[r], 0) + 1
        order = sorted(counts.items(), key=lambda kv: (not kv[0].startswith("all nominal"),
                                                        kv[0].startswith("two or more"), -kv[1], kv[0]))
        return names, order

    def label(self, j, value):
        lab = self.input_labels[j]
        k = int(value) if math.isfinite(value) else -1
        return lab[k] if 0 <= k < len(lab) and k == value else f"{value:g}"

    def run_label(self, r):
        return "nominal run 0" if r == 0 and self.nominal_run else f"run {r}"
