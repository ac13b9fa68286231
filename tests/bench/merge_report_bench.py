#!/usr/bin/env python3
"""Merge and report of 1,000 recorded trials: the wall time of `evbsort runs merge` and of
`evbsort report --plot` on a store of N copies of one real trial (its parts and events), each copy
with its own seed so that the merge keeps them all.

Usage: merge_report_bench.py EVBSORT [--trials N] [--from STORE]
  --from STORE  a results store whose first run has an ended trial (default: run one case A trial,
                seed 1, which takes about a minute)
Prints `merge_1000_trials_s`, `report_1000_trials_s` and their sum (the figure docs/benchmarks.md
records), best of three rounds.
"""
import argparse
import json
import os
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import time


def make_source(evbsort, template, path, trials):
    """A store with one run of `trials` copies of `template`'s first ended trial."""
    if template is None:
        template = os.path.join(os.path.dirname(path), "template.db")
        subprocess.run([evbsort, "run", "--scenario", "case_a", "--trials", "1", "--seed", "1",
                        "--db", template, "--quiet"], check=True, stdout=subprocess.DEVNULL)
    # The template's schema, with its one run as the model of the copies.
    shutil.copyfile(template, path)
    con = sqlite3.connect(path)
    run_id, = con.execute("SELECT run_id FROM trials ORDER BY run_id, trial LIMIT 1").fetchone()
    trial_json, = con.execute("SELECT json FROM trials WHERE run_id = ? AND trial = 1",
                              (run_id,)).fetchone()
    parts = con.execute("SELECT * FROM parts WHERE run_id = ? AND trial = 1", (run_id,)).fetchall()
    events = con.execute("SELECT seq, sim_time_s, type, json FROM events WHERE run_id = ? AND "
                         "trial = 1 ORDER BY seq", (run_id,)).fetchall()
    con.execute("DELETE FROM runs WHERE id != ?", (run_id,))
    for table in ("trials", "parts", "events"):
        con.execute(f"DELETE FROM {table}")
    doc = json.loads(trial_json)
    con.execute("UPDATE runs SET seeds = ?, status = 'finished' WHERE id = ?",
                (json.dumps(list(range(1, trials + 1))), run_id))
    sequence = 0
    for trial in range(1, trials + 1):
        doc["seed"] = trial
        con.execute("INSERT INTO trials VALUES (?, ?, ?, ?, ?, ?, ?)",
                    (run_id, trial, trial, doc["sim_time_s"], doc["wall_time_s"],
                     doc["operator_time_s"], json.dumps(doc)))
        con.executemany(f"INSERT INTO parts VALUES ({','.join('?' * len(parts[0]))})",
                        [(run_id, trial) + tuple(p[2:]) for p in parts])
        rows = []
        for seq, sim_time_s, kind, payload in events:
            sequence += 1
            rows.append((run_id, sequence, trial, sim_time_s, kind, payload))
        con.executemany("INSERT INTO events VALUES (?, ?, ?, ?, ?, ?)", rows)
    con.commit()
    counts = (len(parts), len(events))
    con.close()
    return counts


def timed(command):
    started = time.monotonic()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return time.monotonic() - started


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("evbsort")
    parser.add_argument("--trials", type=int, default=1000)
    parser.add_argument("--from", dest="template")
    args = parser.parse_args()
    evbsort = os.path.abspath(args.evbsort)
    with tempfile.TemporaryDirectory(prefix="evb_merge_bench_") as workdir:
        source = os.path.join(workdir, "source.db")
        parts, events = make_source(evbsort, args.template, source, args.trials)
        print(f"{args.trials} trials of {parts} parts and {events} events each")
        best_merge = best_report = float("inf")
        for _ in range(3):
            target = os.path.join(workdir, "all.db")
            for suffix in ("", "-wal", "-shm"):
                if os.path.exists(target + suffix):
                    os.remove(target + suffix)
            best_merge = min(best_merge, timed([evbsort, "runs", "merge", source, "--db", target]))
            best_report = min(best_report, timed([evbsort, "report", target, "--plot",
                                                  os.path.join(workdir, "plots")]))
        start = timed([evbsort, "--help"])
    print(f"merge_{args.trials}_trials_s {best_merge:.2f}")
    print(f"report_{args.trials}_trials_s {best_report:.2f}")
    print(f"merge_report_{args.trials}_trials_s {best_merge + best_report:.2f}")
    print(f"evbsort_start_s {start:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
