#!/usr/bin/env python3
"""`evbsort campaign PLAN --out DIR` on this machine's pool: plans with an unknown scenario,
operator, field, seed or tree are refused before anything runs, naming the field and its line; a
campaign of two `mini` seeds and two trees (the scenario's own and a variant that collects the
L-brackets only) records each trial in its chunk's store, merges them into all.db and reports
them per tree; a second run of the same plan with one chunk store gone runs that chunk only and
gives the same trials; a folder of another plan is refused.

Usage: campaign_local_test.py EVBSORT
"""
import json
import os
import sqlite3
import subprocess
import sys
import tempfile

EVBSORT = os.path.abspath(sys.argv[1])
ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
        print(f"FAIL: {message}", flush=True)
    return condition


def evbsort(args):
    return subprocess.run([EVBSORT] + args, capture_output=True, text=True)


def without_wall(value):
    if isinstance(value, dict):
        return {k: without_wall(v) for k, v in value.items() if "wall" not in k}
    if isinstance(value, list):
        return [without_wall(v) for v in value]
    return value


def trials_of(db):
    con = sqlite3.connect(db)
    out = {}
    for run_id, tree in con.execute("SELECT id, tree FROM runs"):
        for seed, text in con.execute("SELECT seed, json FROM trials WHERE run_id = ?", (run_id,)):
            out[(tree, seed)] = without_wall(json.loads(text))
    con.close()
    return out


def write(path, text):
    with open(path, "w") as f:
        f.write(text)
    return path


def refused(work, name, text, *expected):
    plan = write(os.path.join(work, name), text)
    out = os.path.join(work, name + ".out")
    result = evbsort(["campaign", plan, "--out", out])
    message = result.stderr.strip()
    check(result.returncode != 0, f"{name}: accepted")
    for part in expected:
        check(part in message, f"{name}: '{part}' not in: {message}")
    check(not os.path.exists(out), f"{name}: the campaign folder was made for a refused plan")


def main():
    with tempfile.TemporaryDirectory(prefix="evb_campaign_local_") as work:
        refused(work, "scenario.json", '{\n  "scenarios": ["mini", "cas_a"],\n  "seeds": [1]\n}\n',
                "/scenarios/1", "line 2", "unknown scenario 'cas_a'", "mini")
        refused(work, "operator.json",
                '{\n  "scenarios": ["mini"],\n  "seeds": [1],\n  "operators": ["none", "robot"]\n}',
                "/operators/1", "line 4", "unknown operator 'robot'")
        refused(work, "web.json", '{"scenarios": ["mini"], "seeds": [1], "operators": ["web"]}',
                "/operators/0", "needs a person")
        refused(work, "field.json", '{\n  "scenarios": ["mini"],\n  "seeds": [1],\n  "colour": 1\n}',
                "/colour", "line 4", "unknown field 'colour'")
        refused(work, "seeds.json", '{"scenarios": ["mini"], "seeds": ["5-2"]}', "/seeds/0")
        refused(work, "tree.json", '{"scenarios": ["mini"], "seeds": [1], "trees": ["no.xml"]}',
                "/trees/0", "no tree file 'no.xml'")
        refused(work, "gen.json", '{"scenarios": ["gen:3-1"], "seeds": [1]}', "/scenarios/0",
                "S1 <= S2")
        gen = write(os.path.join(work, "gen_ok.json"), '{"scenarios": ["gen:5-6"], "seeds": [1]}')
        dry = evbsort(["campaign", gen, "--dry-run"])
        check(dry.returncode == 0 and "scenario gen:5," in dry.stdout
              and "scenario gen:6," in dry.stdout, f"generated layouts dry run: {dry.stdout}")
        refused(work, "json.json", '{"scenarios": ["mini"],, "seeds": [1]}', "not JSON", "line 1")

        # A variant of the shipped tree that collects the L-brackets only.
        variant = write(os.path.join(work, "brackets_only.xml"), f"""<?xml version="1.0"?>
<root BTCPP_format="4" main_tree_to_execute="SortBattery">
  <include path="{ROOT}/assets/trees/collect_class.xml"/>
  <BehaviorTree ID="SortBattery">
    <SubTree ID="CollectClass" name="collect_l_bracket" object_id="l_bracket"
             bin_id="bin_l_bracket" n_attempts="{{attempts_l_bracket}}"
             n_objects="{{n_l_bracket}}"/>
  </BehaviorTree>
</root>
""")
        plan = write(os.path.join(work, "plan.json"), json.dumps({
            "name": "two-trees", "scenarios": ["mini"], "seeds": "1-2",
            "trees": ["default", {"name": "brackets", "file": variant}], "trials_per_chunk": 1}))
        dry = evbsort(["campaign", plan, "--dry-run"])
        check(dry.returncode == 0 and "4 trials in 4 chunks" in dry.stdout, f"dry run: {dry.stdout}")

        folder = os.path.join(work, "campaign")
        first = evbsort(["campaign", plan, "--out", folder, "--jobs", "2", "--quiet"])
        print(first.stdout, end="")
        check(first.returncode == 0, f"campaign exit {first.returncode}: {first.stderr[-2000:]}")
        for k in range(4):
            check(os.path.exists(os.path.join(folder, f"chunk-{k}.db")), f"no chunk-{k}.db")
        merged = trials_of(os.path.join(folder, "all.db"))
        check(sorted(merged) == [("", 1), ("", 2), ("brackets", 1), ("brackets", 2)],
              f"merged trials {sorted(merged)}")
        check("tree=brackets" in first.stdout and "tree=default" in first.stdout,
              "the report has no group per tree")
        for seed in (1, 2):
            whole, brackets = merged.get(("", seed)), merged.get(("brackets", seed))
            if whole is None or brackets is None:
                continue
            placed = {name: c["placed"] for name, c in brackets["classes"].items()}
            check(placed.get("l_bracket") == 1 and sum(placed.values()) == 1,
                  f"the variant tree placed {placed} (the L-bracket only expected)")
            check(sum(c["placed"] for c in whole["classes"].values()) == 4,
                  f"the scenario's tree placed {whole['classes']}")

        # Resume: chunk 2's store is gone; only it runs again, and the trials are the same.
        for suffix in ("", "-wal", "-shm"):
            if os.path.exists(os.path.join(folder, "chunk-2.db" + suffix)):
                os.remove(os.path.join(folder, "chunk-2.db" + suffix))
        status = json.loads(evbsort(["campaign", "status", folder, "--json"]).stdout)
        check([c["state"] for c in status["chunks"]] == ["done", "done", "pending", "done"],
              f"status without chunk 2: {status['chunks']}")
        second = evbsort(["campaign", plan, "--out", folder, "--jobs", "2", "--quiet"])
        check(second.returncode == 0, f"resume exit {second.returncode}: {second.stderr[-2000:]}")
        check("3 ended before, 1 chunks to run" in second.stdout,
              f"the resume ran more than chunk 2: {second.stdout.splitlines()[:1]}")
        check(trials_of(os.path.join(folder, "all.db")) == merged,
              "the resumed campaign gives other trials")

        # The same folder for another plan is refused, and left as it was.
        other = write(os.path.join(work, "other.json"),
                      json.dumps({"scenarios": ["mini"], "seeds": [7]}))
        clash = evbsort(["campaign", other, "--out", folder])
        check(clash.returncode != 0 and "holds another campaign" in clash.stderr,
              f"another plan in the folder: {clash.stderr}")
    if failures:
        return 1
    print("campaign: bad plans refused by field and line; chunks, merge, per-tree report and "
          "resume")
    return 0


if __name__ == "__main__":
    sys.exit(main())
