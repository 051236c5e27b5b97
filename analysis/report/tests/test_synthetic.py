"""The report on synthetic studies (tests/synthetic_study.py): every figure where the data allow it, a
report with reasons where they do not, exit code 2 for bad input; never a traceback (ctest:
Report.SyntheticStudies)."""
import contextlib
import io
import os
import re
import sys
import tempfile
import unittest

import h5py

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
sys.path.insert(0, HERE)

from check_report import check  # noqa: E402
from ppsim_report.report import main  # noqa: E402
from synthetic_study import make_study  # noqa: E402

ALL = list(range(1, 10))


def run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


class Base(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.d = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def report(self, name, expect, absent=(), extra=(), **kw):
        study = make_study(os.path.join(self.d, name + ".h5"), **kw)
        out = os.path.join(self.d, name)
        rc, so, se = run([study, "-o", out, *extra])
        self.assertEqual(rc, 0, se)
        self.assertNotIn("Traceback", se)
        self.assertNotIn("warning", se.lower())  # ours, and matplotlib's (a layout that did not fit)
        problems = check(out, expect, absent, kw.get("comparison", False) and kw.get("illustrative", True))
        self.assertEqual(problems, [])
        with open(os.path.join(out, "report.html"), encoding="utf-8") as f:
            return f.read()


class FullStudies(Base):

    def test_full_study_has_every_figure(self):
        html = self.report("full", ALL, absent=[10], comparison=True, runs=30, ok=27)
        self.assertIn("disperses no choice", html)  # Figure 10: one scenario, said so
        self.assertIn("ILLUSTRATIVE", html)
        self.assertIn('class="out"', html)  # the comparison row outside its envelope is marked
        self.assertIn("first_phase", html)
        self.assertIn("non-finite state at t = # s", html)  # failed runs grouped by reason
        self.assertIn("payload (the heaviest body of the model config (900 kg)", html)

    def test_tests_csv_and_cargo(self):
        csv = os.path.join(self.d, "drops.csv")
        with open(csv, "w") as f:
            f.write("# ILLUSTRATIVE numbers\ndrop_id,event,time_s\nA,pilot_stretch,1.0\nA,main_stretch,3.2\nA,nosuch,1\n")
        html = self.report("csv", ALL, extra=["--tests", csv, "--cargo", "canopy"])
        self.assertIn("ILLUSTRATIVE, NOT MEASUREMENTS", html)
        self.assertIn("nosuch", html)  # the unknown event is listed as left out
        # ... and only it: the phases the drops give are compared (Figure 3), not left out.
        self.assertIn("(left out): nosuch.</div>", html)
        self.assertIn("verdict", html)
        self.assertIn("Attitude of the cargo body 'canopy'", html)
        rc, _, se = run([os.path.join(self.d, "csv.h5"), "-o", os.path.join(self.d, "x"), "--cargo", "nobody"])
        self.assertEqual(rc, 2)
        self.assertIn("--cargo nobody", se)

    def test_failure_scenarios_split_the_landing_speed_and_peak_loads(self):
        html = self.report("choices", ALL + [10], choices=True, runs=40, ok=38)
        # Runs 0..37 ok: r % 5 == 1 -> main1 no_inflation (8 runs), r % 5 == 2 -> main1 skip_reef (8), r % 10 == 3
        # -> main2 skip_reef (4, never together with the others): 8, 12 and 18 all nominal.
        self.assertIn("all nominal (parachute[main*].failure = none)", html)
        self.assertIn("1 × stage[descent].parachute[main*].failure = no_inflation", html)
        self.assertIn("1 × stage[descent].parachute[main*].failure = skip_reef", html)
        self.assertIn("fig10_scenarios.png", html)
        self.assertIn("fig10_scenario_envelopes.png", html)
        rows = {m[0]: int(m[1]) for m in re.findall(r"<tr><td[^>]*>([^<]*)</td><td[^>]*>(\d+)</td>", html)}
        self.assertEqual(rows.get("1 × stage[descent].parachute[main*].failure = no_inflation"), 8)
        self.assertEqual(rows.get("1 × stage[descent].parachute[main*].failure = skip_reef"), 12)
        self.assertEqual(rows.get("all nominal (parachute[main*].failure = none)"), 18)

    def test_incomplete_study(self):
        # No /statistics (an interrupted study): the envelopes come from the kept trajectories.
        html = self.report("partial", ALL, statistics=False)
        self.assertIn("not complete", html)
        self.assertIn("the kept trajectories (the file has no /statistics/envelopes)", html)


class DegenerateStudies(Base):
    def test_one_ok_run(self):
        # One ok run: no σ, no ellipse, no correlation, no convergence; still a report.
        html = self.report("one", [1, 2, 3, 4, 6, 7], absent=[5, 8, 9], runs=5, ok=1)
        self.assertIn("4 of the 5 runs failed", html)

    def test_no_ok_run(self):
        self.report("none", [], absent=ALL, runs=3, ok=0)


    def test_no_events(self):
        # No key times: the landing falls back to the cargo's final position.
        html = self.report("noevents", [1, 2, 6, 7], absent=[3, 4, 5, 8, 9], events=(), phases=False)
        self.assertIn("payload.final_x", html)

    def test_no_trajectories_no_phases_no_inputs_and_a_nan_column(self):
        html = self.report("bare", [4, 5, 6, 7, 9], absent=[1, 2, 3, 8], kept=0, phases=False, nan_event=1, inputs=0)
        self.assertIn("Never reached in an ok run: main_stretch", html)

    def test_stale_figures_are_removed(self):
        study = make_study(os.path.join(self.d, "s.h5"), events=("a", "b"), phases=False)
        out = os.path.join(self.d, "s")
        self.assertEqual(run([study, "-o", out])[0], 0)
        self.assertTrue(os.path.exists(os.path.join(out, "fig2_cargo_attitude.png")))
        make_study(study, kept=0)
        self.assertEqual(run([study, "-o", out])[0], 0)
        self.assertFalse(os.path.exists(os.path.join(out, "fig2_cargo_attitude.png")))
        self.assertEqual(check(out, [4], [1, 2]), [])

    def test_bad_input(self):
        text = os.path.join(self.d, "notes.txt")
        with open(text, "w") as f:
            f.write("not hdf5\n")
        other = os.path.join(self.d, "other.h5")
        with h5py.File(other, "w") as f:
            f.create_group("meta").attrs["kind"] = "something else"
        for path, words in ((os.path.join(self.d, "missing.h5"), "no such file"), (text, "not HDF5"),
                            (other, "expected a dispersion study"), (self.d, "directory")):
            rc, so, se = run([path, "-o", os.path.join(self.d, "out")])
            self.assertEqual(rc, 2, path)
            self.assertIn(words, se)
            self.assertEqual(len(se.strip().splitlines()), 1, se)
        self.assertFalse(os.path.exists(os.path.join(self.d, "out")))
        study = make_study(os.path.join(self.d, "ok.h5"))
        rc, _, se = run([study, "-o", os.path.join(self.d, "out"), "--tests", text])
        self.assertEqual(rc, 2)
        self.assertIn("drop_id", se)


if __name__ == "__main__":
    unittest.main()
