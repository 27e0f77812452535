#!/usr/bin/env python3
"""The account of an endurance run (scripts/soak.sh): one Markdown table
row per configuration from nbv_soak.py's JSON lines, then (with --faults)
one row per fault case from tests/faults_test.py's, then the verdict.
Exits 1 if a configuration is missing its line, lost a goal, grew in
memory after warm-up, or its planning calls drifted, or if a fault case is
missing its row (it failed: the rostest log beside the file says why).

    python3 scripts/soak_report.py SOAK.jsonl [--expect N] [--faults FAULTS.jsonl]
"""
import json
import sys

# Memory: the end may exceed the level after warm-up by this much (KiB) or
# this fraction of it, whichever is larger (allocator noise, one more map
# message held in a queue).
MEMORY_SLACK_KIB = 8 * 1024
MEMORY_SLACK_FRACTION = 0.10
# ...and by this many times the growth of the map's message over the same
# time: a short run ends while the robot still sees new parts of the world,
# and both the mapper and move_base (the planner's copy) hold the map. An
# OcTree node takes 5 bytes in a full map message and, with the
# allocator's overhead, 32 bytes in memory, 112 with its array of eight
# children; with the buffers and grids made from each map, a two-minute
# run measured 30 (move_base) and 35 (the mapper) bytes of memory per byte
# the map's message grew (docs/DESIGN.md §32). Once the robot has seen the
# world the map stops growing, and with it the allowance: memory growing
# then is a leak.
MEMORY_PER_MAP_BYTE = 48.0
# Call times: the last quarter's median may be at most this many times the
# second quarter's (the first holds the warm-up, when the map is small).
DRIFT_RATIO = 2.0
# The fault suite's cases (tests/faults_test.py): the suite, the clock
# jump's two and the map flood.
FAULT_CASES = 7 + 2 + 1


def verdicts(r):
    bad = []
    if not r["goals"]:
        bad.append("no goal ended within the run")
    if r["lost"]:
        bad.append("%d goal(s) lost: %s" % (r["lost"], r["lost_goals"]))
    mp = r.get("map_kib") or {}
    map_growth = max(0.0, (mp.get("end") or 0.0) - (mp.get("after_warm_up") or mp.get("end") or 0.0))
    for name, m in sorted(r["memory_kib"].items()):
        warm, end = m["after_warm_up"], m["end"]
        if warm is None or end is None:
            bad.append("%s: no memory samples" % name)
        elif end - warm > max(MEMORY_SLACK_KIB, MEMORY_SLACK_FRACTION * warm) + MEMORY_PER_MAP_BYTE * map_growth:
            bad.append("%s grew from %d to %d KiB (the map by %.0f KiB)" % (name, warm, end, map_growth))
    q = r["median_call_ms_by_quarter"]
    if q[1] and q[3] and q[3] > DRIFT_RATIO * max(q[1], 1.0):
        bad.append("planning calls drifted: median %.1f ms in the second quarter, %.1f in the last" % (q[1], q[3]))
    return bad


def fault_table(path):
    """Prints the fault table; returns what failed."""
    try:
        with open(path) as f:
            rows = [json.loads(line) for line in f if line.strip()]
    except OSError:
        rows = []
    print()
    print("| fault | what the robot did | reached | aborted | lost | worst call | memory at the end |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        mem = "; ".join("%s %.0f MB" % (n.strip("/"), v / 1024.0) for n, v in sorted(r["memory_kib"].items()) if v)
        print("| %s | %s | %d | %d | %d | %.1f ms | %s |" % (
            r["fault"], r["did"], r["reached"], r["aborted"], r["lost"], r["worst_call_ms"], mem))
    if len(rows) < FAULT_CASES:
        return ["%d of %d fault cases passed (see the rostest logs beside %s)" % (len(rows), FAULT_CASES, path)]
    return []


def main():
    path = sys.argv[1]
    expect = int(sys.argv[sys.argv.index("--expect") + 1]) if "--expect" in sys.argv else 4
    with open(path) as f:
        rows = [json.loads(line) for line in f if line.strip()]
    print("| run | time | goals | reached | aborted (unreachable) | lost | worst call | median call by quarter | memory at half-time → end |")
    print("|---|---|---|---|---|---|---|---|---|")
    failed = []
    for r in rows:
        mem = "; ".join("%s %.0f → %.0f MB" % (n.strip("/"), (m["after_warm_up"] or 0) / 1024.0, (m["end"] or 0) / 1024.0)
                        for n, m in sorted(r["memory_kib"].items()))
        q = " / ".join("-" if v is None else "%.1f" % v for v in r["median_call_ms_by_quarter"])
        print("| %s | %.0f s | %d | %d | %d | %d | %.1f ms | %s ms | %s |" % (
            r["label"], r["seconds"], r["goals"], r["reached"], r["aborted"], r["lost"], r["worst_call_ms"], q, mem))
        failed += ["%s: %s" % (r["label"], b) for b in verdicts(r)]
    if "--faults" in sys.argv:
        failed += fault_table(sys.argv[sys.argv.index("--faults") + 1])
    if len(rows) < expect:
        failed.append("%d of %d runs reported (see the logs beside %s)" % (len(rows), expect, path))
    for f in failed:
        print("soak: FAILED: " + f)
    if not failed:
        print("soak: every goal accounted for, memory flat, call times steady")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
