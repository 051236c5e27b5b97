#!/usr/bin/python3
"""Run a command and write the CPU time it took (user + system of it and its children, in seconds, to the
microsecond) to a file: `bench/cpu_time.py OUT COMMAND...`. Its exit code is the command's.

Why not /usr/bin/time: it prints user and system time to 10 ms each, so a study of 0.09 s reads as 0.08 or 0.10
(±0.05 ms a run at 200 runs); getrusage's sum of the two is the kernel's own count, to the microsecond."""
import resource
import subprocess
import sys

if len(sys.argv) < 3:
    sys.exit("usage: cpu_time.py OUT COMMAND...")
# close_fds=False lets subprocess use posix_spawn (vfork): a forked copy of this interpreter would add its own
# page-table copy, some milliseconds, to the child's time.
code = subprocess.run(sys.argv[2:], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, close_fds=False).returncode
r = resource.getrusage(resource.RUSAGE_CHILDREN)
with open(sys.argv[1], "w") as f:
    f.write(f"{r.ru_utime + r.ru_stime:.6f}\n")
sys.exit(code)
