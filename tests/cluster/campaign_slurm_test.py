#!/usr/bin/env python3
"""`evbsort campaign --engine slurm` on a real one-node Slurm cluster started here: a 4-task
campaign of `mini` gives the trials of a local campaign of the same plan (every figure but the
wall times); a task killed while it runs shows as failed in `campaign status`, the merge job
merges the rest, and a second submission re-runs that chunk only. sbatch missing or failing is a
clear error. The daemons are stopped afterwards, whatever happened.

Usage: campaign_slurm_test.py EVBSORT
Exit 77 (skipped) when Slurm or munge is not installed, except under CI (CI set), where scripts/setup
installs them and their absence is a failure.
"""
import json
import os
import sqlite3
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from slurm_cluster import SlurmCluster, missing_programs  # noqa: E402

EVBSORT = os.path.abspath(sys.argv[1])
SEEDS = [1, 2, 3, 4]
failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
        print(f"FAIL: {message}", flush=True)
    return condition


def without_wall(value):
    if isinstance(value, dict):
        return {k: without_wall(v) for k, v in value.items() if "wall" not in k}
    if isinstance(value, list):
        return [without_wall(v) for v in value]
    return value


def trials_of(db):
    """{(scenario, operator, tree, seed): (trial JSON without wall times, parts)} of a store."""
    con = sqlite3.connect(db)
    out = {}
    for run_id, scenario, operator, tree in con.execute(
            "SELECT id, scenario, operator, tree FROM runs"):
        for trial, seed, text in con.execute(
                "SELECT trial, seed, json FROM trials WHERE run_id = ?", (run_id,)):
            parts = con.execute("SELECT part_id, class, outcome, attempts, time_s FROM parts "
                                "WHERE run_id = ? AND trial = ? ORDER BY part_id",
                                (run_id, trial)).fetchall()
            out[(scenario, operator, tree, seed)] = (without_wall(json.loads(text)), parts)
    con.close()
    return out


def evbsort(args, env, **kwargs):
    return subprocess.run([EVBSORT] + args, env=env, capture_output=True, text=True, **kwargs)


def status(folder, env):
    result = evbsort(["campaign", "status", folder, "--json"], env)
    if result.returncode != 0:
        raise RuntimeError(f"campaign status failed: {result.stderr}")
    return json.loads(result.stdout)


def wait_until(predicate, what, timeout_s):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.5)
    check(False, f"timed out ({timeout_s} s) waiting for {what}")
    return False


def main():
    missing = missing_programs()
    if missing:
        message = f"Slurm/munge not installed (missing: {', '.join(missing)}; scripts/setup " \
                  "installs slurm-wlm and munge)"
        if os.environ.get("CI"):
            print(f"FAIL: {message}")
            return 1
        print(f"SKIP: {message}")
        return 77
    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="evb_campaign_slurm_") as work:
        plan = os.path.join(work, "plan.json")
        with open(plan, "w") as f:
            json.dump({"name": "mini-cluster", "scenarios": ["mini"], "seeds": SEEDS,
                       "trials_per_chunk": 1}, f)

        # The reference: the same plan on this machine's pool.
        local = os.path.join(work, "local")
        result = evbsort(["campaign", plan, "--out", local, "--jobs", "2", "--quiet"], os.environ)
        check(result.returncode == 0, f"local campaign exit {result.returncode}: {result.stderr}")
        reference = trials_of(os.path.join(local, "all.db"))
        check(sorted(k[3] for k in reference) == SEEDS, f"local trials {sorted(reference)}")

        with SlurmCluster(cpus=2) as cluster:
            env = cluster.env
            folder = os.path.join(work, "slurm")
            # Without sbatch on PATH, and with an sbatch that refuses: clear errors.
            no_slurm = dict(env, PATH="/nonexistent")
            result = evbsort(["campaign", plan, "--engine", "slurm", "--out",
                              os.path.join(work, "no-sbatch")], no_slurm)
            check(result.returncode != 0 and "sbatch is not on PATH" in result.stderr,
                  f"sbatch missing: exit {result.returncode}, {result.stderr.strip()}")
            result = evbsort(["campaign", plan, "--engine", "slurm", "--out",
                              os.path.join(work, "bad-partition"),
                              "--sbatch-arg=--partition=no_such_partition"], env)
            check(result.returncode != 0 and "sbatch failed" in result.stderr and
                  "partition" in result.stderr,
                  f"sbatch failing: exit {result.returncode}, {result.stderr.strip()}")

            # Four tasks and the merge job after them.
            result = evbsort(["campaign", plan, "--engine", "slurm", "--out", folder], env)
            print(result.stdout, end="", flush=True)
            if not check(result.returncode == 0, f"submission: {result.stderr}"):
                return 1
            with open(os.path.join(folder, "campaign.json")) as f:
                submission = json.load(f)["submissions"][-1]
            job, merge_job = submission["job_id"], submission["merge_job_id"]
            check(submission["chunks"] == [0, 1, 2, 3], f"submitted chunks {submission}")
            check(merge_job != "", "no merge job submitted")

            # Kill task 0 once it runs and has begun writing its chunk.
            chunk0 = os.path.join(folder, "chunk-0.db")
            wait_until(lambda: cluster.job_states(job).get(0) == "RUNNING" and
                       os.path.exists(chunk0), "task 0 to run", 120)
            time.sleep(1.0)
            subprocess.run(["scancel", f"{job}_0"], env=env, check=True)
            wait_until(lambda: not any(s in ("PENDING", "RUNNING", "COMPLETING") for s in
                                       list(cluster.job_states(job).values()) +
                                       list(cluster.job_states(merge_job).values())),
                       "the array and the merge job to end", 240)
            after_kill = status(folder, env)
            states = {c["chunk"]: c["state"] for c in after_kill["chunks"]}
            check(states == {0: "failed", 1: "done", 2: "done", 3: "done"},
                  f"status after the kill: {after_kill['chunks']}")
            check(after_kill["chunks"][0]["note"].startswith("CANCELLED"),
                  f"chunk 0's note: {after_kill['chunks'][0]}")
            text = evbsort(["campaign", "status", folder], env).stdout
            check("failed" in text and "1 failed" in text, f"status text:\n{text}")
            # The merge job merged what had ended.
            merged = os.path.join(folder, "all.db")
            if check(os.path.exists(merged), "the merge job wrote no all.db"):
                partial = trials_of(merged)
                check(sorted(k[3] for k in partial) == [2, 3, 4],
                      f"merge job's all.db has seeds {sorted(k[3] for k in partial)}")

            # Resume: only chunk 0 is submitted again; then all four trials are there.
            result = evbsort(["campaign", plan, "--engine", "slurm", "--out", folder, "--wait"],
                             env)
            print(result.stdout, end="", flush=True)
            check(result.returncode == 0, f"resume exit {result.returncode}: {result.stderr}")
            check("tasks 0 (one per chunk)" in result.stdout, "the resume did not submit chunk 0 only")
            with open(os.path.join(folder, "campaign.json")) as f:
                submissions = json.load(f)["submissions"]
            check(submissions[-1]["chunks"] == [0], f"resumed chunks {submissions[-1]['chunks']}")
            final = status(folder, env)
            check(final["done"] == 4 and final["failed"] == 0, f"final status {final['chunks']}")
            merged_trials = trials_of(merged)
            check(merged_trials.keys() == reference.keys(),
                  f"trials {sorted(merged_trials)} vs local {sorted(reference)}")
            for key, (doc, parts) in reference.items():
                if key in merged_trials:
                    check(merged_trials[key][0] == doc, f"trial {key}: other figures than local")
                    check(merged_trials[key][1] == parts, f"trial {key}: other parts than local")
            report = evbsort(["report", merged, "--by", "scenario,operator,tree", "--json"], env)
            groups = json.loads(report.stdout) if report.returncode == 0 else []
            check(len(groups) == 1 and groups[0]["trials"] == 4, f"report groups {groups}")
            if failures:
                for name in ("slurmctld", "slurmd"):
                    print(cluster.log(name))
                for log in sorted(os.listdir(os.path.join(folder, "logs"))):
                    with open(os.path.join(folder, "logs", log)) as f:
                        print(f"--- {log}\n{f.read()[-2000:]}")
    print(f"({time.monotonic() - started:.0f} s)")
    if failures:
        return 1
    print("the Slurm campaign gives the local campaign's trials; a killed task is failed, "
          "resumed alone")
    return 0


if __name__ == "__main__":
    sys.exit(main())
