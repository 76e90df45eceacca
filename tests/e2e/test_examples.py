"""Every request in examples/ is valid (build/rotor validate): the README and
docs point users at them, so a contract change that breaks one fails here.

Stdlib only; prints "N passed, N failed" last.
"""
import glob
import os
import subprocess
import traceback

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
BUILD = os.environ.get("ROTOR_BUILD", os.path.join(ROOT, "build"))
ROTOR = os.path.join(BUILD, "rotor")


def check(cond, what=""):
    if not cond:
        raise AssertionError(str(what)[:2000])


def test_every_example_validates():
    files = sorted(glob.glob(os.path.join(ROOT, "examples", "*.json")))
    check(len(files) >= 10, files)
    for f in files:
        p = subprocess.run([ROTOR, "validate", f], capture_output=True, timeout=60)
        check(p.returncode == 0, "%s: %s" % (os.path.basename(f), p.stderr.decode()))
    print("measured: %d examples valid" % len(files))


def main():
    passed = failed = 0
    for name, fn in sorted(globals().items()):
        if name.startswith("test_") and callable(fn):
            try:
                fn()
                passed += 1
                print("ok   " + name)
            except Exception:
                failed += 1
                print("FAIL " + name)
                traceback.print_exc()
    print("%d passed, %d failed" % (passed, failed))
    raise SystemExit(1 if failed else 0)


if __name__ == "__main__":
    main()
