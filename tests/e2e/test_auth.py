"""Bearer tokens (real build/rotord with --token-file, --log-level debug).

  - every /v1/ route and method answers 401 + WWW-Authenticate: Bearer + a
    problem document for a missing, wrong, malformed or other-scheme token,
    and does nothing (no job is created by a rejected POST);
  - the right token passes every route; /healthz, /readyz, /metrics stay open;
  - no token, right or wrong, ever appears in the daemon's log (stderr),
    not even one sent in a query string.

The comparison itself is constant time: tests/unit/test_srv_auth.c.
Stdlib only; prints "N passed, N failed" last.
"""
import os
import sys
import uuid

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import BUILD, Daemon, check, run  # noqa: E402

ROTORD = os.path.join(BUILD, "rotord")
TOKEN = "auth-" + uuid.uuid4().hex
WRONG = "wrong-" + uuid.uuid4().hex
D = None
JOB = None
SMALL = {"analysis": "response", "solver": {"transient_revs": 2, "record_revs": 8,
                                            "steps_per_rev": 16}}


def routes():
    j = JOB
    return [("GET", "/v1/jobs"), ("HEAD", "/v1/jobs"), ("POST", "/v1/jobs"),
            ("GET", "/v1/jobs?status=successful&limit=1"), ("GET", "/v1/jobs/" + j),
            ("HEAD", "/v1/jobs/" + j), ("DELETE", "/v1/jobs/" + j),
            ("GET", "/v1/jobs/%s?wait=1" % j), ("GET", "/v1/jobs/%s/result" % j),
            ("GET", "/v1/jobs/%s/events" % j), ("POST", "/v1/validate"),
            ("GET", "/v1/presets/paper"), ("PUT", "/v1/jobs"), ("PATCH", "/v1/jobs/" + j),
            ("GET", "/v1/jobs/" + "0" * 32), ("GET", "/v1/jobs/not-an-id")]


BAD_AUTH = [None, "Bearer " + WRONG, "Bearer ", "Bearer", "bearer  " + WRONG,
            "Basic " + TOKEN, TOKEN, "Bearer " + TOKEN[:-1], "Bearer " + TOKEN + "x",
            "Bearer " + TOKEN.upper(), "Token " + TOKEN]


def call(method, path, auth):
    h = {} if auth is None else {"Authorization": auth}
    body = None
    if method in ("POST", "PUT", "PATCH"):
        body = dict(SMALL, speed=1000 + uuid.uuid4().int % 1000)
    return D.http(method, path, body, h, token=None)


def test_every_v1_route_rejects_missing_and_wrong_tokens():
    n = 0
    for method, path in routes():
        for auth in BAD_AUTH:
            s, h, b = call(method, path, auth)
            check(s == 401, "%s %s with %r: %s" % (method, path, auth and auth[:12], s))
            check(h.get("www-authenticate", "").startswith("Bearer"), (method, path, h))
            if method != "HEAD":
                check(h.get("content-type") == "application/problem+json", (method, path, h))
                check(b'"status":401' in b, b)
            n += 1
    s, h, doc = D.json("GET", "/v1/jobs?limit=1000")
    check(len(doc["jobs"]) == 1, "a rejected POST created a job: %d jobs" % len(doc["jobs"]))
    print("auth: %d requests without a valid token, all 401" % n)


def test_the_right_token_passes_every_route():
    for method, path in routes():
        if method == "DELETE":
            continue
        s, h, b = call(method, path, "Bearer " + TOKEN)
        check(s != 401, "%s %s with the token: 401" % (method, path))
    for path in ("/healthz", "/readyz", "/metrics"):
        s, h, b = D.http("GET", path, token=None)
        check(s == 200, (path, s))


def test_no_token_appears_in_the_log():
    D.http("GET", "/v1/jobs?access_token=" + TOKEN)
    D.http("GET", "/v1/jobs/%s?token=%s" % (JOB, WRONG))
    D.http("POST", "/v1/jobs", dict(SMALL, spede=TOKEN))
    s, h, b = D.http("GET", "/v1/jobs", headers={"Authorization": "Bearer " + WRONG}, token=None)
    check(s == 401)
    D.http("GET", "/metrics")
    text = "\n".join(D.lines)
    check(len(D.lines) > 20, "too few log lines to judge: %d" % len(D.lines))
    for secret in (TOKEN, WRONG, TOKEN[5:21]):
        check(secret not in text, "a token appears in the log: %r" % [
            line for line in D.lines if secret in line][:2])
    s, h, m = D.http("GET", "/metrics", token=None)
    check(TOKEN.encode() not in m and WRONG.encode() not in m, "a token in /metrics")


TESTS = [test_every_v1_route_rejects_missing_and_wrong_tokens,
         test_the_right_token_passes_every_route, test_no_token_appears_in_the_log]


def main():
    global D, JOB
    if not os.access(ROTORD, os.X_OK):
        return run(TESTS, "%s not built" % ROTORD)
    D = Daemon(ROTORD, args=["--workers", "1", "--log-level", "debug"], token=TOKEN).start()
    try:
        JOB = D.submit(SMALL)["id"]
        D.wait_status(JOB)
        return run([t for t in TESTS if not sys.argv[1:] or t.__name__ in sys.argv[1:]])
    finally:
        D.close()


if __name__ == "__main__":
    sys.exit(main())
