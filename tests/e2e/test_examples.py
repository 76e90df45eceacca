"""Every request in examples/ is valid (build/rotor validate): the README and
docs point users at them, so a contract change that breaks one fails here.

Stdlib only; prints "N passed, N failed" last.
"""
import glob
import os
import subprocess
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import ROTOR, check, run as run_tests  # noqa: E402


def test_every_example_validates():
    files = sorted(glob.glob(os.path.join(ROOT, "examples", "*.json")))
    check(len(files) >= 10, files)
    for f in files:
        p = subprocess.run([ROTOR, "validate", f], capture_output=True, timeout=60)
        check(p.returncode == 0, "%s: %s" % (os.path.basename(f), p.stderr.decode()))
    print("measured: %d examples valid" % len(files))


if __name__ == "__main__":
    sys.exit(run_tests([f for n, f in sorted(globals().items())
                        if n.startswith("test_") and callable(f)]))
