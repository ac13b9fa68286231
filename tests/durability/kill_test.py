#!/usr/bin/env python3
"""SIGKILL durability: `evbsort run` and `evbsort serve` are killed at several points of a trial
and the results store must still hold everything recorded before the kill, consistently.

Kill points are chosen from what the store shows (read through a second SQLite connection: the
progress row, the parts and trials tables), so they land at the same place of the trial on a slow
or a fast machine. After each kill:
  - PRAGMA integrity_check is ok;
  - every ended trial is intact (its parts, none unfinished, as many as its report lists);
  - the interrupted trial lists all of its parts, and every part seen placed before the kill is
    still placed; the store never counts more placed parts than it lists;
  - `runs list` and `runs show --json` (or, for the server, a restarted server's /api/runs and
    /api/runs/{id}/report) agree on the totals, and the run reads as interrupted.

Usage: kill_test.py EVBSORT [cli|serve]
"""
import json
import os
import re
import socket
import sqlite3
import subprocess
import sys
import tempfile
import time
import urllib.request

EVBSORT = os.path.abspath(sys.argv[1])
MODES = sys.argv[2:] or ["cli", "serve"]
SCENARIO = "mini"  # four parts, ~10 s of wall time per trial
PARTS_PER_TRIAL = 4
TIMEOUT_S = 120
failures = []


def check(condition, what):
    if not condition:
        failures.append(what)
        print("FAIL:", what, flush=True)


def query(db, sql, args=()):
    """Reads through a connection of our own, as any other reader of the store would."""
    if not os.path.exists(db):
        return []
    try:
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5)
        try:
            return con.execute(sql, args).fetchall()
        finally:
            con.close()
    except sqlite3.OperationalError:
        return []  # the schema is not there yet


def wait_for(condition, what, process):
    deadline = time.monotonic() + TIMEOUT_S
    while time.monotonic() < deadline:
        if condition():
            return True
        if process.poll() is not None:
            check(False, f"{what}: the process ended (exit {process.returncode}) before the kill point")
            return False
        time.sleep(0.05)
    check(False, f"{what}: not reached within {TIMEOUT_S} s")
    return False


def placed_rows(db, trial):
    return {row[0] for row in query(
        db, "SELECT part_id FROM parts WHERE run_id = 1 AND trial = ? AND outcome = 'placed'",
        (trial,))}


def progress_placed(db):
    """The run's progress row: what `runs list` showed of a trial going on."""
    rows = query(db, "SELECT parts_placed FROM runs WHERE id = 1")
    return rows[0][0] if rows else 0


def kill(process):
    process.kill()  # SIGKILL: no handler runs, nothing is flushed
    process.wait()


def check_store(db, label, placed_before):
    """What any reader finds in the store after the kill; returns (placed, total) over its parts."""
    con = sqlite3.connect(db)
    try:
        check(con.execute("PRAGMA integrity_check").fetchone()[0] == "ok", f"{label}: integrity")
        ended = [row[0] for row in con.execute(
            "SELECT trial FROM trials WHERE run_id = 1 ORDER BY trial")]
        for trial in ended:
            outcomes = [row[0] for row in con.execute(
                "SELECT outcome FROM parts WHERE run_id = 1 AND trial = ?", (trial,))]
            report = json.loads(con.execute(
                "SELECT json FROM trials WHERE run_id = 1 AND trial = ?", (trial,)).fetchone()[0])
            check(len(outcomes) == len(report["parts"]) == PARTS_PER_TRIAL,
                  f"{label}: ended trial {trial} keeps its {PARTS_PER_TRIAL} parts ({len(outcomes)})")
            check("unfinished" not in outcomes, f"{label}: ended trial {trial} has unfinished parts")
        for trial, seen in placed_before.items():
            if trial in ended:
                continue
            rows = {row[0]: row[1] for row in con.execute(
                "SELECT part_id, outcome FROM parts WHERE run_id = 1 AND trial = ?", (trial,))}
            if rows:  # the interrupted trial: listed from its start
                check(len(rows) == PARTS_PER_TRIAL,
                      f"{label}: interrupted trial {trial} lists all its parts ({len(rows)})")
                progress_placed = con.execute(
                    "SELECT parts_placed FROM runs WHERE id = 1").fetchone()[0]
                placed_now = sum(outcome == "placed" for outcome in rows.values())
                check(placed_now >= progress_placed,
                      f"{label}: progress says {progress_placed} placed, parts list {placed_now}")
            for part in seen:
                check(rows.get(part) == "placed", f"{label}: {part} placed before the kill is kept")
        placed, total = con.execute(
            "SELECT SUM(outcome = 'placed'), COUNT(*) FROM parts WHERE run_id = 1").fetchone()
        return placed or 0, total
    finally:
        con.close()


def cli_kill_points():
    """(label, trials, condition on the store) for a 3-trial `evbsort run`."""
    return [
        ("trial 1, before any part is placed",
         lambda db: len(query(db, "SELECT 1 FROM parts WHERE run_id = 1 AND trial = 1")) > 0),
        ("trial 1, one part placed", lambda db: progress_placed(db) >= 1),
        ("right after trial 1 ended",
         lambda db: len(query(db, "SELECT 1 FROM trials WHERE run_id = 1")) >= 1),
        ("trial 2, two parts placed",
         lambda db: len(query(db, "SELECT 1 FROM trials WHERE run_id = 1")) >= 1 and
         progress_placed(db) >= 2),
    ]


def test_cli(workdir):
    for index, (label, condition) in enumerate(cli_kill_points()):
        db = os.path.join(workdir, f"cli_{index}.db")
        process = subprocess.Popen(
            [EVBSORT, "run", "--scenario", SCENARIO, "--trials", "3", "--seed", "1", "--db", db,
             "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        reached = wait_for(lambda: condition(db), f"cli {label}", process)
        placed_before = {trial: placed_rows(db, trial) for trial in (1, 2, 3)}
        kill(process)
        if not reached:
            continue
        print(f"cli, killed at {label}: placed before the kill "
              f"{ {t: len(p) for t, p in placed_before.items()} }", flush=True)
        placed, total = check_store(db, f"cli {label}", placed_before)
        listing = subprocess.run([EVBSORT, "runs", "list", "--db", db], capture_output=True,
                                 text=True, check=True).stdout
        row = next((line for line in listing.splitlines()[1:] if line.split()[0] == "1"), "")
        check("interrupted" in row, f"cli {label}: runs list says interrupted ({row!r})")
        match = re.search(r"\s(\d+)/(\d+)\s", row)
        shown = json.loads(subprocess.run([EVBSORT, "runs", "show", "1", "--json", "--db", db],
                                          capture_output=True, text=True, check=True).stdout)
        summary = shown["summary"]
        check(match is not None and (int(match.group(1)), int(match.group(2))) ==
              (summary["placed"], summary["total"]) == (placed, total),
              f"cli {label}: runs list {match.group(0).strip() if match else row!r}, runs show "
              f"{summary['placed']}/{summary['total']}, parts {placed}/{total}")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def http(port, method, path, body=None):
    request = urllib.request.Request(f"http://127.0.0.1:{port}{path}", method=method,
                                     data=None if body is None else json.dumps(body).encode(),
                                     headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=10) as response:
        return json.loads(response.read())


def start_server(db, port):
    process = subprocess.Popen([EVBSORT, "serve", "--port", str(port), "--db", db],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        try:
            http(port, "GET", "/api/health")
            return process
        except OSError:
            time.sleep(0.1)
    kill(process)
    raise RuntimeError("the server did not answer /api/health within 30 s")


def test_serve(workdir):
    points = [
        ("server run, before any part is placed",
         lambda db: len(query(db, "SELECT 1 FROM parts WHERE run_id = 1")) > 0),
        ("server run, two parts placed", lambda db: progress_placed(db) >= 2),
    ]
    for index, (label, condition) in enumerate(points):
        db = os.path.join(workdir, f"serve_{index}.db")
        port = free_port()
        server = start_server(db, port)
        http(port, "POST", "/api/runs", {"scenario": SCENARIO, "seed": 1, "operator": "auto"})
        reached = wait_for(lambda: condition(db), label, server)
        placed_before = {1: placed_rows(db, 1)}
        kill(server)
        if not reached:
            continue
        print(f"{label}: placed before the kill {len(placed_before[1])}", flush=True)
        placed, total = check_store(db, label, placed_before)
        server = start_server(db, port)
        try:
            runs = http(port, "GET", "/api/runs")
            runs = runs.get("runs", runs) if isinstance(runs, dict) else runs
            run = next((r for r in runs if str(r["id"]) == "1"), None)
            check(run is not None and run["status"] == "interrupted",
                  f"{label}: the restarted server lists the run as interrupted ({run})")
            report = http(port, "GET", "/api/runs/1/report")
            summary = report["summary"]
            check(run is not None and (run["trials_placed"], run["trials_total"]) ==
                  (summary["placed"], summary["total"]) == (placed, total),
                  f"{label}: list {run and (run['trials_placed'], run['trials_total'])}, report "
                  f"{summary['placed']}/{summary['total']}, parts {placed}/{total}")
        finally:
            kill(server)


def main():
    with tempfile.TemporaryDirectory(prefix="evb_kill_") as workdir:
        if "cli" in MODES:
            test_cli(workdir)
        if "serve" in MODES:
            test_serve(workdir)
    if failures:
        print(f"{len(failures)} check(s) failed")
        return 1
    print("every kill point left a consistent store")
    return 0


if __name__ == "__main__":
    sys.exit(main())
