"""Drop-test data (data/hcads/README.md): '#' comment lines, then a header `drop_id,event,time_s`."""
import csv
import math
import os

from .errors import BadInput


class TestData:
    def __init__(self, path, header, drops, order):
        self.path = path
        self.header = header  # the comment lines, '#' stripped
        self.drops = drops  # {drop_id: {event: time_s}}
        self.order = order  # drop ids in file order
        self.illustrative = "ILLUSTRATIVE" in header.upper()

    def events(self):
        seen = []
        for d in self.order:
            for e in self.drops[d]:
                if e not in seen:
                    seen.append(e)
        return seen

    def values(self, quantity):
        """[(drop_id, value)] of a quantity ('event' or 'phase:<name>' once phases are added)."""
        out = []
        for d in self.order:
            v = self.drops[d].get(quantity)
            if v is not None and math.isfinite(v):
                out.append((d, v))
        return out

    def add_phases(self, phases, origins=()):
        """Each drop's phase durations from its own event times, by the study's /phases definitions.

        Two readings of the drop-test format (data/hcads/README.md) apply: an event of `origins` (one at
        t = 0 in every run of the study, e.g. ramp_clear) is at 0 in a drop too, whose times are measured
        from it; and a start or end that lists several events uses those the drop has (its first or last),
        as a drop records the cluster's line stretch once. A phase is left out of a drop that has none of
        its start or end events."""
        for d in self.order:
            times = dict(self.drops[d])
            for e in origins:
                times.setdefault(e, 0.0)
            for ph in phases:
                have = {k: [e for e in ph[k] if e in times] for k in ("start", "end")}
                if not have["start"] or not have["end"]:
                    continue
                v = phase_duration(dict(ph, **have), lambda e: times[e])
                if math.isfinite(v):
                    self.drops[d]["phase:" + ph["name"]] = v


def pick(times, how):
    if any(not math.isfinite(t) for t in times) or not times:
        return math.nan
    return max(times) if how == "last" else min(times)


def phase_duration(ph, time_of):
    """t(end) - t(start) of a phase definition {name, start: [..], start_pick, end: [..], end_pick};
    NaN when any named event has no time (the spec of /phases)."""
    t0 = pick([time_of(e) for e in ph["start"]], ph["start_pick"])
    t1 = pick([time_of(e) for e in ph["end"]], ph["end_pick"])
    return t1 - t0


def read_tests(path):
    if not os.path.isfile(path):
        raise BadInput(f"{path}: no such test-data file")
    header = []
    rows = []
    try:
        with open(path, newline="", encoding="utf-8") as f:
            lines = f.read().splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise BadInput(f"{path}: cannot read the test data ({e})")
    body = []
    for no, line in enumerate(lines, 1):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            header.append(s.lstrip("#").strip())
        else:
            body.append((no, line))
    if not body:
        raise BadInput(f"{path}: expected a header line 'drop_id,event,time_s', found no data")
    reader = csv.reader([b for _, b in body])
    cols = [c.strip() for c in next(reader)]
    for need in ("drop_id", "event", "time_s"):
        if need not in cols:
            raise BadInput(f"{path}:{body[0][0]}: expected a column '{need}' in the header, found {','.join(cols)}")
    i_d, i_e, i_t = cols.index("drop_id"), cols.index("event"), cols.index("time_s")
    drops, order = {}, []
    for (no, _), row in zip(body[1:], reader):
        if len(row) < len(cols):
            raise BadInput(f"{path}:{no}: expected {len(cols)} columns, found {len(row)}")
        d, e = row[i_d].strip(), row[i_e].strip()
        try:
            t = float(row[i_t])
        except ValueError:
            raise BadInput(f"{path}:{no}: time_s: expected a number, found '{row[i_t].strip()}'")
        if d not in drops:
            drops[d] = {}
            order.append(d)
        drops[d][e] = t
    return TestData(path, "\n".join(header), drops, order)
