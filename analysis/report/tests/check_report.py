#!/usr/bin/python3
"""Checks a report directory written by `ppsim report` (used by tests/cli/test_report.sh and the Python tests).

Usage: check_report.py DIR [--expect 1,2,4] [--absent 3] [--illustrative]
Exit 0 when DIR/report.html exists, is self-contained (no script, no remote URL), every <img> it references
exists beside it and is a valid PNG of nontrivial size, every expected figure number is shown, every absent
one is explained instead, and no figure failed with an internal error; 1 otherwise, with the reasons.
"""
import os
import re
import struct
import sys
import zlib


def png_problem(path):
    """None if path is a valid PNG of at least 300 x 200 pixels with image data, else why not."""
    with open(path, "rb") as f:
        data = f.read()
    if len(data) < 5000:
        return f"{len(data)} bytes, expected a figure of at least 5000"
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        return "not a PNG (signature)"
    pos, w, h, idat = 8, 0, 0, b""
    while pos + 8 <= len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        chunk = data[pos + 8:pos + 8 + length]
        crc = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])[0]
        if zlib.crc32(kind + chunk) & 0xFFFFFFFF != crc:
            return f"bad CRC in chunk {kind!r}"
        if kind == b"IHDR":
            w, h = struct.unpack(">II", chunk[:8])
        elif kind == b"IDAT":
            idat += chunk
        elif kind == b"IEND":
            break
        pos += 12 + length
    else:
        return "no IEND chunk (truncated)"
    if w < 300 or h < 200:
        return f"{w} x {h} pixels, expected at least 300 x 200"
    try:
        raw = zlib.decompress(idat)
    except zlib.error as e:
        return f"image data does not decompress ({e})"
    if len(raw) < h:
        return "image data too short"
    return None


def check(outdir, expect=(), absent=(), illustrative=False):
    problems = []
    path = os.path.join(outdir, "report.html")
    if not os.path.isfile(path):
        return [f"{path} does not exist"]
    with open(path, encoding="utf-8") as f:
        text = f.read()
    if "<script" in text.lower():
        problems.append("report.html has a <script>")
    if re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", text):
        problems.append("report.html references a remote URL")
    imgs = re.findall(r'<img src="([^"]+)"', text)
    if not imgs and expect:
        problems.append("report.html references no image")
    for name in imgs:
        p = os.path.join(outdir, name)
        if os.path.dirname(name) or not os.path.isfile(p):
            problems.append(f"{name}: referenced but not in {outdir}")
            continue
        why = png_problem(p)
        if why:
            problems.append(f"{name}: {why}")
    shown = set(int(m) for m in re.findall(r'alt="Figure (\d+)[a-h]?:', text))
    for n in expect:
        if n not in shown:
            problems.append(f"figure {n} is not in the report")
    for n in absent:
        if n in shown:
            problems.append(f"figure {n} is in the report, expected it to be skipped")
        elif not re.search(rf'id="fig{n}">.*?</h3>\s*<p class="skipped">Not made: ', text, re.S):
            problems.append(f"figure {n} is neither shown nor explained")
    if "internal error" in text:
        problems.append("a figure failed with an internal error: " + re.findall(r"internal error[^<]*", text)[0])
    if illustrative and "ILLUSTRATIVE" not in text:
        problems.append("the test data are illustrative but the report does not say so")
    return problems


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    outdir = argv[1]
    expect, absent, illus = [], [], False
    i = 2
    while i < len(argv):
        if argv[i] == "--expect":
            expect = [int(x) for x in argv[i + 1].split(",") if x]
            i += 2
        elif argv[i] == "--absent":
            absent = [int(x) for x in argv[i + 1].split(",") if x]
            i += 2
        elif argv[i] == "--illustrative":
            illus = True
            i += 1
        else:
            print(f"check_report.py: unknown argument {argv[i]}", file=sys.stderr)
            return 2
    problems = check(outdir, expect, absent, illus)
    for p in problems:
        print(f"check_report.py: {outdir}: {p}", file=sys.stderr)
    if not problems:
        print(f"check_report.py: {outdir}: ok (figures {sorted(expect)} shown, {sorted(absent)} explained)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
