"""clients/curl/*.sh against a real rotord with a bearer token: every
script once, HTTP errors as exit status 22 with the problem document on
stdout.  Stdlib only (and curl)."""
import json
import os
import shutil
import subprocess
import sys
import uuid

HERE = os.path.dirname(os.path.abspath(__file__))
CURL_DIR = os.path.join(HERE, "..", "..", "clients", "curl")
sys.path.insert(0, os.path.join(HERE, "..", "fake"))
from harness import BUILD, Daemon, check, run  # noqa: E402

ROTORD = os.path.join(BUILD, "rotord")
TOKEN = "curl-" + uuid.uuid4().hex
SMALL = {"transient_revs": 20, "record_revs": 16, "steps_per_rev": 64}
D = None


def sh(script, *args, token=TOKEN, stdin=None, timeout=60):
    env = dict(os.environ, ROTORD_URL="http://127.0.0.1:%d/" % D.port)
    env.pop("ROTORD_TOKEN", None)
    if token:
        env["ROTORD_TOKEN"] = token
    p = subprocess.run([os.path.join(CURL_DIR, script)] + list(args), input=stdin,
                       capture_output=True, text=True, env=env, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def request_file(name, doc):
    path = os.path.join(D.tmp.name, name)
    with open(path, "w") as f:
        json.dump(doc, f)
    return path


def test_submit_wait_result_status_events_list():
    with open(os.path.join(CURL_DIR, "paper.json")) as f:
        paper = json.load(f)
    check(paper == {"analysis": "response", "speed": 2400, "attitude": "pitch", "G": 5,
                    "rub": {"disk1": True, "disk2": True}}, paper)
    req = request_file("paper-small.json", dict(paper, solver=SMALL))
    rc, out, err = sh("submit.sh", req, "-H", "Idempotency-Key: curl-test-1")
    check(rc == 0, err)
    job = json.loads(out)
    rc, out, err = sh("wait.sh", job["id"])
    check(rc == 0 and json.loads(out)["status"] == "successful", (rc, out, err))
    res = os.path.join(D.tmp.name, "res.json")
    rc, out, err = sh("result.sh", job["id"], res)
    check(rc == 0 and json.load(open(res))["orbit"][0]["node"] == "disk1", err)
    rc, out, err = sh("result.sh", job["id"])
    check(rc == 0 and json.loads(out)["schema"] == "rotor-result/1", err)
    rc, out, err = sh("status.sh", job["id"], "1")
    check(rc == 0 and json.loads(out)["progress"] == 100, err)
    rc, out, err = sh("events.sh", job["id"])
    check(rc == 0 and "event: end" in out and '"status":"successful"' in out, out)
    rc, out, err = sh("list.sh", "successful", "5")
    check(rc == 0 and job["id"] in [j["id"] for j in json.loads(out)["jobs"]], out)
    rc, out, err = sh("submit.sh", "-", stdin=json.dumps(dict(paper, solver=SMALL)))
    check(rc == 0 and json.loads(out)["id"] == job["id"], out)   # cached: same job


def test_validate_preset_cancel_errors():
    rc, out, err = sh("validate.sh", "-", stdin='{"analysis": "response", "G": -1}')
    check(rc == 22 and json.loads(out)["errors"][0]["pointer"] == "/G", (rc, out))
    rc, out, err = sh("validate.sh", request_file("ok.json", {"analysis": "campbell"}))
    check(rc == 0 and json.loads(out)["sweep"]["step"] == 50, out)
    rc, out, err = sh("preset.sh")
    check(rc == 0 and "bearing1" in json.loads(out)["bearings"], out)
    long = request_file("long.json", {"analysis": "bifurcation",
                                      "sweep": {"from": 500, "to": 3000, "step": 5}})
    rc, out, err = sh("submit.sh", long)
    check(rc == 0, err)
    job_id = json.loads(out)["id"]
    rc, out, err = sh("result.sh", job_id)
    check(rc == 22 and json.loads(out)["status"] == 409, (rc, out))
    rc, out, err = sh("cancel.sh", job_id)
    check(rc == 0 and json.loads(out)["status"] == "dismissed", out)
    rc, out, err = sh("wait.sh", job_id)
    check(rc == 1 and json.loads(out)["status"] == "dismissed", (rc, out))
    rc, out, err = sh("list.sh", token=None)
    check(rc == 22 and json.loads(out)["status"] == 401, (rc, out))
    rc, out, err = sh("status.sh", "0" * 32)
    check(rc == 22 and json.loads(out)["status"] == 404, (rc, out))
    rc, out, err = sh("wait.sh", "0" * 32, timeout=10)
    check(rc == 1, (rc, out, err))
    rc, out, err = sh("cancel.sh")
    check(rc == 2 and "usage" in err, (rc, err))


def main():
    global D
    if not os.path.exists(ROTORD):
        return run([], skip_reason="%s not built" % ROTORD)
    if shutil.which("curl") is None:
        return run([], skip_reason="curl is not installed")
    D = Daemon(ROTORD, token=TOKEN, args=["--workers", "2"]).start()
    try:
        return run([test_submit_wait_result_status_events_list,
                    test_validate_preset_cancel_errors])
    finally:
        D.close()


if __name__ == "__main__":
    sys.exit(main())
