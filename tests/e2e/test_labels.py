"""Finding and comparing runs (issue 15, item 5): a request's optional
"name" and "tags" are kept with the job and listed, never hashed;
GET /v1/jobs filters by analysis, status, tag, name and id_prefix, lists
each job's key parameters, and answers an unknown query parameter with
400; the Python CLI takes any unique id prefix.

Against the real build/rotord (validation of name and tags is api/'s)
and build/rotord-fake (listing).  Stdlib only; prints "N passed, N failed"
last.
"""
import json
import os
import subprocess
import sys
import uuid

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import BUILD, Daemon, check, run  # noqa: E402

ROTORD = os.path.join(BUILD, "rotord")
FAKE = os.path.join(BUILD, "rotord-fake")
CLIENT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "clients",
                      "python")
SMALL = {"analysis": "response", "solver": {"transient_revs": 2, "record_revs": 8,
                                            "steps_per_rev": 16}}


def test_name_and_tags_are_validated_and_never_hashed():
    d = Daemon(ROTORD, args=["--workers", "1"]).start()
    try:
        plain = dict(SMALL, speed=1234.5)
        named = dict(plain, name="rig A: run 1", tags=["pitch", "G=5".replace("=", "-"),
                                                      "batch.3"])
        s, h, canon = d.json("POST", "/v1/validate", named)
        check(s == 200 and "name" not in canon and "tags" not in canon, (s, canon))
        s, h, canon2 = d.json("POST", "/v1/validate", plain)
        check(canon == canon2, "name/tags changed the normalised request")
        a = d.submit(named)
        check(a["name"] == "rig A: run 1" and a["tags"] == ["pitch", "G-5", "batch.3"], a)
        d.wait_status(a["id"])
        s, h, b = d.json("POST", "/v1/jobs", dict(plain, name="another name"))
        check(s == 200 and b["id"] == a["id"] and b["request_hash"] == a["request_hash"],
              "a different name is the same request: %s %s" % (s, b))
        for bad, ptr in ((dict(plain, name="x" * 129), "/name"), (dict(plain, name=""), "/name"),
                         (dict(plain, name="semi;colon"), "/name"),
                         (dict(plain, tags="pitch"), "/tags"),
                         (dict(plain, tags=["t%d" % i for i in range(17)]), "/tags"),
                         (dict(plain, tags=["ok", "y" * 65]), "/tags/1"),
                         (dict(plain, tags=["ok", 3]), "/tags/1")):
            s, h, doc = d.json("POST", "/v1/validate", bad)
            check(s == 400 and ptr in [e["pointer"] for e in doc["errors"]],
                  "%s: %s %s" % (ptr, s, doc))
        s, h, page = d.json("GET", "/v1/jobs?name=rig%20A%3A%20run%201")
        check([j["id"] for j in page["jobs"]] == [a["id"]], page)
        p = page["jobs"][0]["params"]
        check(p["analysis"] == "response" and p["speed"] == 1234.5 and "attitude" in p and
              "G" in p and p["preset"] == "paper", p)
    finally:
        d.close()


def test_list_filters_and_unknown_parameters():
    d = Daemon(FAKE, args=["--workers", "2"]).start()
    try:
        tag = "t" + uuid.uuid4().hex[:8]
        a = d.submit({"analysis": "response", "fake": {"ms": 5}, "tags": [tag, "x"],
                      "name": "first"})
        b = d.submit({"analysis": "campbell", "fake": {"ms": 6}, "tags": [tag]})
        c = d.submit({"analysis": "response", "fake": {"ms": 7}, "name": "first"})
        for j in (a, b, c):
            d.wait_status(j["id"])

        def ids(q):
            s, h, page = d.json("GET", "/v1/jobs?" + q)
            check(s == 200, (q, s, page))
            return [j["id"] for j in page["jobs"]]
        check(ids("tag=" + tag) == [b["id"], a["id"]], ids("tag=" + tag))
        check(ids("tag=%s&analysis=campbell" % tag) == [b["id"]], "tag + analysis")
        # every analysis is a filter value (the list once stopped at campbell)
        for an in ("regime_map", "periodic", "continuation", "unbalance_response"):
            check(ids("tag=%s&analysis=%s" % (tag, an)) == [], an)
        check(ids("name=first") == [c["id"], a["id"]], "name")
        check(ids("name=first&tag=x") == [a["id"]], "name + tag")
        check(ids("status=successful&tag=" + tag) == [b["id"], a["id"]], "status + tag")
        check(ids("id_prefix=" + a["id"][:6]) == [a["id"]] or
              a["id"] in ids("id_prefix=" + a["id"][:6]), "id_prefix")
        check(ids("id_prefix=" + a["id"]) == [a["id"]], "a whole id as prefix")
        for bad in ("colour=red", "tags=x", "analysis=nope", "id_prefix=XYZ", "statuss=running"):
            s, h, doc = d.json("GET", "/v1/jobs?" + bad)
            check(s == 400 and doc["status"] == 400, "%s: %s" % (bad, s))
        s, h, doc = d.json("GET", "/v1/jobs?colour=red")
        check("colour" in doc["detail"], doc)
    finally:
        d.close()


def cli(d, *args):
    env = dict(os.environ, PYTHONPATH=CLIENT, ROTORD_URL="http://127.0.0.1:%d" % d.port)
    return subprocess.run([sys.executable, "-m", "rotorclient"] + list(args), env=env,
                          capture_output=True, text=True, timeout=60)


def test_cli_takes_a_unique_id_prefix():
    d = Daemon(FAKE, args=["--workers", "2"]).start()
    try:
        jobs = [d.submit({"analysis": "response", "fake": {"ms": 5 + i}}) for i in range(40)]
        for j in jobs:
            d.wait_status(j["id"])
        ids = [j["id"] for j in jobs]
        # a prefix that only one id has, and one that several share
        unique = next(i[:k] for k in range(4, 33) for i in ids
                      if sum(x.startswith(i[:k]) for x in ids) == 1)
        target = next(i for i in ids if i.startswith(unique))
        r = cli(d, "status", unique)
        check(r.returncode == 0 and json.loads(r.stdout)["id"] == target, (r.stdout, r.stderr))
        r = cli(d, "result", unique[:8] if len(unique) <= 8 else unique)
        check(r.returncode == 0 and json.loads(r.stdout)["schema"] == "rotor-result/1",
              r.stderr)
        # ambiguous: two real ids rarely share 4 digits, so the daemon's
        # id_prefix answer is asked with a 1-digit prefix that several share
        sys.path.insert(0, CLIENT)
        from rotorclient.client import Client
        c = Client("http://127.0.0.1:%d" % d.port)
        digit = max("0123456789abcdef", key=lambda x: sum(i.startswith(x) for i in ids))
        many = c.list(id_prefix=digit, limit=10)["jobs"]
        check(len(many) > 1, "no shared first digit among 40 ids")
        real_list = c.list
        c.list = lambda **kw: real_list(**dict(kw, id_prefix=digit))
        try:
            c.resolve_id(many[0]["id"][:4])
            check(False, "an ambiguous prefix was resolved")
        except ValueError as e:
            check("ambiguous" in str(e) and many[0]["id"] in str(e), str(e))
        shared, matches = digit, many
        r = cli(d, "status", "abc")
        check(r.returncode == 1 and "at least 4" in r.stderr, r.stderr)
        r = cli(d, "status", "ffff" if not any(i.startswith("ffff") for i in ids) else "0000")
        check(r.returncode == 1 and "no job" in r.stderr, r.stderr)
        print("cli: status %s -> %s; ambiguous prefix %s (%d matches) refused" %
              (unique, target, shared, len(matches)))
    finally:
        d.close()


TESTS = [test_name_and_tags_are_validated_and_never_hashed,
         test_list_filters_and_unknown_parameters, test_cli_takes_a_unique_id_prefix]


def main():
    for p in (ROTORD, FAKE):
        if not os.access(p, os.X_OK):
            return run(TESTS, "%s not built" % p)
    only = sys.argv[1:]
    return run([t for t in TESTS if not only or t.__name__ in only])


if __name__ == "__main__":
    sys.exit(main())
