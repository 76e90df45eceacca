"""Stdlib-only helpers for rotord's end-to-end tests (tests/e2e/test_server*.py).

Daemon starts rotord (or rotord-fake) on a free loopback port (--listen
127.0.0.1:0; the port is read from the "listening on" log line) with a
temporary data directory; http() talks to it; run() executes the test
functions and prints "N passed, N failed" last.
"""
import http.client
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
import traceback

BUILD = os.environ.get("ROTOR_BUILD") or os.path.join(
    os.path.dirname(os.path.abspath(__file__)), "..", "..", "build")


class Daemon:
    def __init__(self, binary, data=None, args=(), token=None, env=None):
        self.binary = binary
        self.tmp = tempfile.TemporaryDirectory(prefix="rotord-test-")
        self.data = data or os.path.join(self.tmp.name, "data")
        self.args = list(args)
        self.token = token
        self.env = env
        self.token_file = None
        if token is not None:
            self.token_file = os.path.join(self.tmp.name, "tokens")
            with open(self.token_file, "w") as f:
                f.write("# test tokens\nother-token-1234\n%s\n" % token)
        self.proc = None
        self.lines = []
        self.port = None

    def start(self, timeout=10):
        cmd = [self.binary, "--listen", "127.0.0.1:0", "--data", self.data] + self.args
        if self.token_file:
            cmd += ["--token-file", self.token_file]
        env = dict(os.environ)
        env.update(self.env or {})
        self.lines = []
        self.port = None
        self.proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                     env=env)
        ready = threading.Event()

        def reader(proc, lines):
            for raw in proc.stderr:
                line = raw.decode("utf-8", "replace").rstrip("\n")
                lines.append(line)
                if "listening on http://" in line:
                    self.port = int(line.split("listening on http://")[1].split()[0]
                                    .rsplit(":", 1)[1])
                    ready.set()
            ready.set()

        threading.Thread(target=reader, args=(self.proc, self.lines), daemon=True).start()
        if not ready.wait(timeout) or self.port is None:
            self.kill()
            raise RuntimeError("rotord did not start:\n" + "\n".join(self.lines[-20:]))
        return self

    def http(self, method, path, body=None, headers=None, token="default", timeout=30):
        """Returns (status, headers as a lower-case dict, body bytes)."""
        h = dict(headers or {})
        if token == "default":
            token = self.token
        if token is not None:
            h.setdefault("Authorization", "Bearer " + token)
        if isinstance(body, (dict, list)):
            body = json.dumps(body).encode()
            h.setdefault("Content-Type", "application/json")
        elif isinstance(body, str):
            body = body.encode()
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=timeout)
        try:
            conn.request(method, path, body=body, headers=h)
            r = conn.getresponse()
            data = r.read()
            return r.status, {k.lower(): v for k, v in r.getheaders()}, data
        finally:
            conn.close()

    def json(self, method, path, body=None, headers=None, **kw):
        s, h, b = self.http(method, path, body, headers, **kw)
        return s, h, (json.loads(b) if b else None)

    def submit(self, req, headers=None):
        s, h, doc = self.json("POST", "/v1/jobs", req, headers)
        if s not in (200, 202):
            raise AssertionError("submit: %d %s" % (s, doc))
        return doc

    def wait_status(self, job_id, statuses=("successful", "failed", "dismissed"), timeout=30):
        end = time.time() + timeout
        while time.time() < end:
            s, h, doc = self.json("GET", "/v1/jobs/%s?wait=5" % job_id)
            assert s == 200, (s, doc)
            if doc["status"] in statuses:
                return doc
        raise AssertionError("job %s not %s in %ss" % (job_id, statuses, timeout))

    def signal(self, sig):
        self.proc.send_signal(sig)

    def wait_exit(self, timeout=15):
        return self.proc.wait(timeout)

    def kill(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()

    def stop(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(15)
            except subprocess.TimeoutExpired:
                self.kill()

    def close(self):
        self.stop()
        self.tmp.cleanup()


def check(cond, msg=""):
    if not cond:
        raise AssertionError(msg)


def run(tests, skip_reason=None):
    """Runs the test functions; prints one line each and the total last."""
    passed = failed = 0
    if skip_reason:
        print("SKIP: %s" % skip_reason)
        print("0 passed, 0 failed")
        return 0
    for t in tests:
        t0 = time.time()
        try:
            t()
            passed += 1
            print("PASS %s (%.2f s)" % (t.__name__, time.time() - t0))
        except Exception:
            failed += 1
            print("FAIL %s (%.2f s)" % (t.__name__, time.time() - t0))
            traceback.print_exc(file=sys.stdout)
        sys.stdout.flush()
    print("%d passed, %d failed" % (passed, failed))
    return 1 if failed else 0
