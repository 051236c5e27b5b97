"""The envelope report of a ppsim dispersion study (docs/report.md)."""
