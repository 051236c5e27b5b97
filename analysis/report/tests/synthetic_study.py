"""Synthetic study files in the layout of docs/output.md ("Output of ppsim mc"), for the report's tests:
the cases a real study rarely has (one ok run, no trajectories, no events, NaN columns, /phases and
/comparison, which this ppsim does not write yet)."""
import math
import warnings

import h5py
import numpy as np

LEVELS = np.array([0.00135, 0.025, 0.5, 0.975, 0.99865])
STR = h5py.string_dtype()


def _summary(g, name, v, unit):
    v = np.asarray(v, float)
    v = v[np.isfinite(v)]
    s = g.create_group(name)
    n = v.size
    vals = {"n": n, "mean": v.mean() if n else math.nan, "std": v.std(ddof=1) if n > 1 else math.nan,
            "min": v.min() if n else math.nan, "max": v.max() if n else math.nan}
    vals["se_mean"] = vals["std"] / math.sqrt(n) if n > 1 else math.nan
    vals["se_std"] = math.nan
    for k, x in vals.items():
        s.create_dataset(k, data=float(x)).attrs["units"] = "1" if k == "n" else unit
    q = np.quantile(v, LEVELS) if n else np.full(5, math.nan)
    s.create_dataset("quantiles", data=q).attrs["units"] = unit
    s.create_dataset("quantile_ci", data=np.column_stack([q, q])).attrs["units"] = unit


def _strings(g, name, values):
    g.create_dataset(name, data=np.array(values, dtype=object), dtype=STR).attrs["units"] = "1"


def make_study(path, runs=30, ok=None, events=("pilot_stretch", "main_stretch", "landing"), phases=True, kept=4,
               comparison=False, statistics=True, nan_event=None, envelopes=True, seed=0, inputs=3,
               illustrative=True, choices=False):
    """A study of `runs` runs (the first `ok` ok, the rest failed) with the given events; returns the path. With
    `choices`, two more inputs are the categorical failure modes of two mains (/inputs/labels, nominal_values):
    run r has main1 = no_inflation for r % 5 == 1, skip_reef for r % 5 == 2, main2 = skip_reef for r % 10 == 3,
    and its riser peak and landing speed depend on the scenario."""
    rng = np.random.default_rng(seed)
    ok = runs if ok is None else ok
    N, P, E = runs, inputs, len(events)
    code = np.array([1] * ok + [2] * (N - ok), dtype=np.uint8)
    X = rng.uniform(0.8, 1.2, size=(N, P))
    with h5py.File(path, "w") as f:
        m = f.create_group("meta")
        for k, v in {"kind": "dispersion study", "config_path": "synthetic.toml", "dispersion_path": "synthetic.disp.toml",
                     "seed_text": str(seed), "runs_text": str(N), "sampling": "pseudo", "nominal_run": "true",
                     "complete": "true" if statistics else "false", "ppsim_version": "test", "created_utc": "now",
                     "config_text": "[[body]]\nname = \"canopy\"\nmass = 10.0\n[[body]]\nname = \"payload\"\nmass = 900.0\n"}.items():
            m.attrs[k] = v
        st = f.create_group("status")
        st.create_dataset("code", data=code).attrs["units"] = "1"
        _strings(st, "reason", [""] * ok + [f"simulation: non-finite state at t = {1.5 + i:.3f} s" for i in range(N - ok)])
        g = f.create_group("inputs")
        _strings(g, "names", [f"body[payload].param{j}" for j in range(P)])
        _strings(g, "units", ["1"] * P)
        _strings(g, "distributions", ["X ~ uniform(min = 0.8, max = 1.2)"] * P)
        g.create_dataset("config_values", data=np.ones(P))
        if choices:
            mode = np.zeros((N, 2))
            r = np.arange(N)
            mode[r % 5 == 1, 0] = 1
            mode[r % 5 == 2, 0] = 2
            mode[r % 10 == 3, 1] = 2
            del g["names"], g["units"], g["distributions"], g["config_values"]
            _strings(g, "names", [f"body[payload].param{j}" for j in range(P)]
                     + [f"stage[descent].parachute[main{k}].failure" for k in (1, 2)])
            _strings(g, "paths", [f"body[payload].param{j}" for j in range(P)] + ["stage[descent].parachute[main*].failure"] * 2)
            _strings(g, "units", ["1"] * (P + 2))
            _strings(g, "distributions", ["X ~ uniform(min = 0.8, max = 1.2)"] * P
                     + ['X ~ categorical("none" = 0.8, "no_inflation" = 0.1, "skip_reef" = 0.1)'] * 2)
            g.create_dataset("config_values", data=np.zeros(P + 2))
            _strings(g, "labels", [""] * P + ['["none", "no_inflation", "skip_reef"]'] * 2)
            g.create_dataset("nominal_values", data=np.zeros(P + 2))
            g.create_dataset("values", data=np.column_stack([X.reshape(N, P), mode]))
        else:
            g.create_dataset("values", data=X.reshape(N, P))
        # Key times: a chain driven by the inputs, the last one a landing with a position.
        T = np.full((N, E), math.nan)
        pos = np.full((N, E, 3), math.nan)
        base = 0.0
        for j, e in enumerate(events):
            base += 1.0 + j
            T[:, j] = base * (X[:, j % P] if P else 1.0) + 0.05 * rng.normal(size=N)
            if e == "landing":
                pos[:, j] = np.column_stack([400 + 50 * rng.normal(size=N), np.full(N, 1.2), 30 * rng.normal(size=N)])
        if nan_event is not None and E:
            T[:, nan_event] = math.nan
        T[ok:] = math.nan
        k = f.create_group("keytimes")
        _strings(k, "names", list(events))
        k.create_dataset("time", data=T.reshape(N, E)).attrs["units"] = "s"
        k.create_dataset("position", data=pos.reshape(N, E, 3)).attrs["units"] = "m"
        k.create_dataset("velocity", data=np.zeros((N, E, 3))).attrs["units"] = "m/s"
        # Outputs: two lines' peaks (one never loaded), the landing speed, the payload's final position.
        names = ["t_end", "riser.peak_tension", "riser.peak_tension_time", "slack.peak_tension", "payload.final_x",
                 "payload.final_z", "landing.speed"]
        units = ["s", "N", "s", "N", "m", "m", "m/s"]
        O = np.column_stack([np.full(N, 60.0), 5e4 * X[:, 0] if P else np.full(N, 5e4), np.full(N, 2.0), np.zeros(N),
                             400 + 50 * rng.normal(size=N), 30 * rng.normal(size=N), 8 + rng.normal(size=N)])
        if choices:
            O[:, 1] *= np.where(mode.max(axis=1) == 2, 3.0, 1.0)  # a skipped stage: a larger opening load
            O[:, 6] += np.where((mode == 1).any(axis=1), 4.0, 0.0)  # a failed main: a faster landing
        O[ok:] = math.nan
        o = f.create_group("outputs")
        _strings(o, "names", names)
        _strings(o, "units", units)
        o.create_dataset("values", data=O)
        if phases and E >= 2:
            ph = f.create_group("phases")
            _strings(ph, "names", ["first_phase", "unreached_phase"])
            _strings(ph, "start", [events[0], events[0]])
            _strings(ph, "start_pick", ["first", "first"])
            _strings(ph, "end", [",".join(events[1:]), "never_fires"])
            _strings(ph, "end_pick", ["first", "first"])
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # the failed runs' rows are all NaN
                D = np.column_stack([np.nanmin(T[:, 1:], axis=1) - T[:, 0], np.full(N, math.nan)])
            ph.create_dataset("duration", data=D).attrs["units"] = "s"
        # Kept trajectories: 'payload' all along, 'bag' in stage 1 only, 'canopy' from stage 2 on.
        tr = f.create_group("trajectories")
        kept_ok = []
        for r in range(min(kept, N)):
            g = tr.create_group(str(r))
            if code[r] != 1:
                continue
            kept_ok.append(r)
            n = 200 + 10 * r
            t = np.arange(n) * 0.1
            g.create_dataset("t", data=t).attrs["units"] = "s"
            for b, (i0, i1) in {"payload": (0, n), "bag": (0, 30), "canopy": (25, n)}.items():
                p = np.full((n, 3), math.nan)
                p[i0:i1] = np.column_stack([50 * t[i0:i1] * X[r, 0] if P else 50 * t[i0:i1], 600 - 9 * t[i0:i1],
                                            rng.normal(size=i1 - i0).cumsum()])
                a = np.full((n, 3), math.nan)
                a[i0:i1] = np.column_stack([0.1 * np.sin(t[i0:i1]), 0.3 * np.cos(t[i0:i1]),
                                            np.angle(np.exp(1j * 0.5 * t[i0:i1]))])
                bg = g.create_group(f"bodies/{b}")
                bg.create_dataset("position", data=p).attrs["units"] = "m"
                bg.create_dataset("attitude", data=a).attrs["units"] = "rad"
                if choices:  # the velocity, for the envelopes by scenario (Figure 10b)
                    bg.create_dataset("velocity", data=np.gradient(p, 0.1, axis=0)).attrs["units"] = "m/s"
            g.create_dataset("lines/riser/tension", data=1e3 * np.abs(np.sin(t))).attrs["units"] = "N"
        if statistics:
            s = f.create_group("statistics")
            s.create_dataset("quantile_levels", data=LEVELS)
            s.create_dataset("runs_ok", data=float(ok))
            s.create_dataset("runs_failed", data=float(N - ok))
            kg = s.create_group("keytimes")
            for j, e in enumerate(events):
                _summary(kg, e, T[code == 1, j], "s")
            og = s.create_group("outputs")
            for j, n in enumerate(names):
                _summary(og, n, O[code == 1, j], units[j])
            if phases and E >= 2:
                pg = s.create_group("phases")
                for j, n in enumerate(["first_phase", "unreached_phase"]):
                    _summary(pg, n, D[code == 1, j], "s")
            if envelopes and kept_ok:
                env = s.create_group("envelopes")
                tl = max((f[f"trajectories/{r}/t"][()] for r in kept_ok), key=len)
                env.create_dataset("t", data=tl)
                env.create_dataset("runs", data=np.array(kept_ok, float))
                for b in ("payload", "bag", "canopy"):
                    S = np.full((len(kept_ok), tl.size, 3), math.nan)
                    for i, r in enumerate(kept_ok):
                        p = f[f"trajectories/{r}/bodies/{b}/position"][()]
                        S[i, :p.shape[0]] = p
                    e = env.create_group(f"bodies/{b}/position")
                    q = np.full((tl.size, 3, 5), math.nan)
                    mean = np.full((tl.size, 3), math.nan)
                    cnt = np.isfinite(S[:, :, 0]).sum(axis=0).astype(float)
                    for c in range(3):
                        for i in range(tl.size):
                            v = S[:, i, c][np.isfinite(S[:, i, c])]
                            if v.size:
                                mean[i, c] = v.mean()
                                q[i, c] = np.quantile(v, LEVELS)
                    e.create_dataset("n", data=cnt)
                    e.create_dataset("mean", data=mean).attrs["units"] = "m"
                    e.create_dataset("std", data=np.zeros_like(mean)).attrs["units"] = "m"
                    e.create_dataset("quantiles", data=q).attrs["units"] = "m"
        if comparison and E:
            c = f.create_group("comparison")
            for k, v in {"tests_path": "synthetic.csv", "created_utc": "now", "illustrative": "true" if illustrative else "false",
                         "verdict": "1 outside", "envelope": "quantile 0.135-99.865 %"}.items():
                c.attrs[k] = v
            q = [events[0], events[0], "phase:first_phase"]
            _strings(c, "quantity", q)
            _strings(c, "drop_id", ["D1", "D2", "D1"])
            mu = float(np.nanmean(T[:, 0]))
            for k2, v in {"test_value": [mu, mu + 100.0, 1.0], "mean": [mu] * 3, "std": [0.1] * 3, "z": [0, 1000, 0],
                          "percentile": [50, 100, 50], "lo_3sigma": [mu - 0.3] * 3, "hi_3sigma": [mu + 0.3] * 3,
                          "q_lo": [mu - 0.3] * 3, "q_hi": [mu + 0.3] * 3, "min": [mu - 0.3] * 3, "max": [mu + 0.3] * 3}.items():
                c.create_dataset(k2, data=np.array(v, float)).attrs["units"] = "s"
            for k2, v in {"inside_3sigma": [1, 0, 1], "inside_quantiles": [1, 0, 1], "inside_minmax": [1, 0, 1]}.items():
                c.create_dataset(k2, data=np.array(v, np.uint8)).attrs["units"] = "1"
    return path
