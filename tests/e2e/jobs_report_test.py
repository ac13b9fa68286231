#!/usr/bin/env python3
"""`evbsort run --jobs 2` gives the report and the store of `--jobs 1` for the same seeds: every
figure but the wall-clock ones, trial by trial, in seed order.

Usage: jobs_report_test.py EVBSORT
"""
import json
import os
import sqlite3
import subprocess
import sys
import tempfile

EVBSORT = os.path.abspath(sys.argv[1])


def without_wall(value):
    if isinstance(value, dict):
        return {k: without_wall(v) for k, v in value.items() if "wall" not in k}
    if isinstance(value, list):
        return [without_wall(v) for v in value]
    return value


def run(workdir, jobs):
    report = os.path.join(workdir, f"jobs{jobs}.json")
    db = os.path.join(workdir, f"jobs{jobs}.db")
    subprocess.run([EVBSORT, "run", "--scenario", "mini", "--trials", "2", "--seed", "3",
                    "--jobs", str(jobs), "--db", db, "--report", report, "--quiet"],
                   check=True, stdout=subprocess.DEVNULL)
    with open(report) as f:
        doc = json.load(f)
    con = sqlite3.connect(db)
    parts = con.execute("SELECT trial, part_id, class, outcome, attempts, time_s FROM parts "
                        "ORDER BY trial, part_id").fetchall()
    trials = [json.loads(row[0]) for row in
              con.execute("SELECT json FROM trials ORDER BY trial").fetchall()]
    con.close()
    return without_wall(doc), parts, without_wall(trials)


def main():
    with tempfile.TemporaryDirectory(prefix="evb_jobs_") as workdir:
        one = run(workdir, 1)
        two = run(workdir, 2)
    ok = True
    for name, a, b in zip(("report", "stored parts", "stored trials"), one, two):
        if a != b:
            print(f"FAIL: --jobs 2 gives another {name} than --jobs 1")
            ok = False
    if [t["seed"] for t in one[0]["trials"]] != [3, 4]:
        print("FAIL: the report's trials are not in seed order")
        ok = False
    if ok:
        print("--jobs 2 gives the same report and store as --jobs 1")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
