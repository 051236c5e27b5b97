"""The calibration section of the report: a calib.h5 of `ppsim calibrate` (docs/calibrate.md, layout in
docs/output.md "Calibration file"): per fit the fitted parameters with standard errors and verdicts, what
the data cannot separate, the correlation matrix, and per drop and target the measured and fitted values
with their residuals."""
import math

import h5py
import numpy as np

from . import html
from .errors import BadInput


def _strings(ds):
    return [x.decode() if isinstance(x, bytes) else str(x) for x in ds[()]] if ds.shape != (0,) else []


def _attr(obj, name, default=""):
    v = obj.attrs.get(name, default)
    return v.decode() if isinstance(v, bytes) else v


def section(path):
    """The HTML of the calibration section; BadInput when `path` is not a calibration file."""
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise BadInput(f"--calibration {path}: expected a calibration file of ppsim calibrate, found none ({e})")
    with f:
        if "fits" not in f or "parameters" not in f or "targets" not in f:
            raise BadInput(f"--calibration {path}: expected a calibration file of ppsim calibrate (/fits, /parameters, "
                           f"/targets), found another HDF5 file")
        meta = f["meta"]
        pnames = _strings(f["parameters/names"])
        punits = _strings(f["parameters/units"])
        tnames = _strings(f["targets/names"])
        tkinds = _strings(f["targets/kinds"])
        tunits = _strings(f["targets/units"])
        sigma = f["targets/sigma"][()]
        parts = ["<h2 id=\"calibration\">Calibration</h2>"]
        parts.append(f"<p>From <code>{html.esc(path)}</code> (<code>ppsim calibrate</code> {html.esc(_attr(meta, 'ppsim_version'))}, "
                     f"{html.esc(_attr(meta, 'created_utc'))}): model <code>{html.esc(_attr(meta, 'model'))}</code>, fit "
                     f"<code>{html.esc(_attr(meta, 'fit'))}</code>, tests <code>{html.esc(_attr(meta, 'tests'))}</code>, "
                     f"mode {html.esc(_attr(meta, 'mode'))}, {int(meta.attrs.get('simulations', 0))} simulations. Residual = "
                     f"fitted − measured; standard errors from the Gauss–Newton covariance (docs/calibrate.md).</p>")
        if _attr(meta, "illustrative") == "true":
            parts.append("<div class=\"banner\">The calibration's test data are ILLUSTRATIVE, NOT MEASUREMENTS: the "
                         "fitted values say nothing about the real system.</div>")
        for k, name in enumerate(_strings(f["fits/names"])):
            g = f[f"fits/{k}"]
            drops = _strings(g["drops"])
            parts.append(f"<h3>Fit {html.esc(name)} ({len(drops)} drop(s)): {html.esc(_attr(g, 'status'))}</h3>")
            parts.append(f"<p class=\"small\">{int(g.attrs.get('iterations', 0))} iterations, "
                         f"{int(g.attrs.get('simulations', 0))} simulations, residual variance "
                         f"{html.num(g.attrs.get('residual_variance', math.nan))}.</p>")
            value, start, se = g["value"][()], g["start"][()], g["std_error"][()]
            verdict = _strings(g["verdict"])
            rows = []
            for j, p in enumerate(pnames):
                cls = "in" if verdict[j].startswith("identified") else "out"
                rows.append([p, punits[j], html.num(start[j], 6), html.num(value[j], 6),
                             html.num(se[j], 3) if math.isfinite(se[j]) else "∞", (html.esc(verdict[j]), cls)])
            parts.append(html.table(["parameter", "unit", "start", "fitted", "std error", "verdict"], rows, left=2))
            for c in _strings(g["null_combinations"]):
                parts.append(f"<div class=\"warn\">Not identifiable: {html.esc(c)}</div>")
            corr = g["correlation"][()]
            if len(pnames) > 1:
                parts.append("<p class=\"small\">Correlation matrix of the fitted parameters:</p>")
                parts.append(html.table([""] + [str(j + 1) for j in range(len(pnames))],
                                        [[f"{j + 1}: {p}"] + [html.num(x, 3) for x in corr[j]] for j, p in enumerate(pnames)]))
            meas, sim = g["measured"][()], g["simulated"][()]
            rows = []
            for d, drop in enumerate(drops):
                for t, tn in enumerate(tnames):
                    r = sim[d, t] - meas[d, t]
                    z = r / sigma[t]
                    rows.append([drop, ("phase:" if tkinds[t] == "phase" else "") + tn, tunits[t], html.num(meas[d, t], 6),
                                 html.num(sim[d, t], 6), html.num(r, 3), (html.num(z, 3), "out" if abs(z) > 3 else "")])
            parts.append(html.table(["drop", "target", "unit", "measured", "fitted", "residual", "residual/σ"], rows, left=3))
        return "\n".join(parts)
