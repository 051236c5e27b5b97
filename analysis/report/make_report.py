#!/usr/bin/python3
"""The envelope report of a dispersion study of `ppsim mc` (docs/report.md); `ppsim report` runs it.

Usage: /usr/bin/python3 analysis/report/make_report.py STUDY.h5 -o DIR [--tests CSV] [--cargo BODY] [--view PAGE]
Writes DIR/report.html and its PNG figures. Exit codes: 0 done, 2 bad input (no such file, not a study,
bad test data), 1 an internal error.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from ppsim_report.report import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
