#!/usr/bin/env python3
"""Table of where a Chrome trace's time goes, by operator: the self time of each
operator name (its duration minus the operators nested inside it on the same thread),
summed over the trace, with its share and call count; then the inclusive time of
trj's own stage scopes (names starting with "trj::": posing, encoders, residual,
poisson in the forward pass).

  python3 benchmarks/trace_summary.py TRACE.json [--top 25] [--json]

TRACE.json: what `build/benchmarks/train_step_timing --trace` (LibTorch's legacy
profiler) writes, or any Chrome trace of complete ("X") or begin/end ("B"/"E") events.
Exit codes: 0, 2 unreadable or malformed trace.
"""
import argparse
import collections
import json
import sys


def load_events(path):
    with open(path) as f:
        data = json.load(f)
    events = data["traceEvents"] if isinstance(data, dict) else data
    spans = []  # (tid, start_us, end_us, name)
    open_by_tid = collections.defaultdict(list)
    for e in events:
        ph = e.get("ph")
        if ph == "X":
            spans.append((e.get("tid", 0), float(e["ts"]), float(e["ts"]) + float(e.get("dur", 0)), e["name"]))
        elif ph == "B":
            open_by_tid[e.get("tid", 0)].append(e)
        elif ph == "E":
            stack = open_by_tid[e.get("tid", 0)]
            if stack:
                b = stack.pop()
                spans.append((b.get("tid", 0), float(b["ts"]), float(e["ts"]), b["name"]))
    return spans


def self_times(spans):
    """Self time per name: nested spans (same thread, inside another) are subtracted."""
    total = collections.Counter()
    inclusive = collections.Counter()
    calls = collections.Counter()
    by_tid = collections.defaultdict(list)
    for s in spans:
        by_tid[s[0]].append(s)
    for tid, ss in by_tid.items():
        ss.sort(key=lambda s: (s[1], -s[2]))
        stack = []  # [end, name, child_time]
        def close(entry):
            end, name, start, child = entry
            total[name] += (end - start) - child
            inclusive[name] += end - start
            if stack:
                stack[-1][3] += end - start
        for _, start, end, name in ss:
            while stack and stack[-1][0] <= start:
                close(stack.pop())
            stack.append([end, name, start, 0.0])
            calls[name] += 1
        while stack:
            close(stack.pop())
    return total, calls, inclusive


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("trace")
    ap.add_argument("--top", type=int, default=25)
    ap.add_argument("--json", action="store_true", help="one JSON object instead of the table")
    a = ap.parse_args()
    try:
        spans = load_events(a.trace)
    except (OSError, ValueError, KeyError, TypeError) as e:
        print(f"trace_summary: {a.trace}: {e}", file=sys.stderr)
        return 2
    total, calls, inclusive = self_times(spans)
    stages = sorted(((n, t) for n, t in inclusive.items() if n.startswith("trj::")), key=lambda x: -x[1])
    grand = sum(total.values()) or 1.0
    rows = total.most_common(a.top)
    if a.json:
        print(json.dumps({"total_ms": grand / 1e3,
                          "operators": [{"name": n, "ms": t / 1e3, "share": t / grand, "calls": calls[n]} for n, t in rows],
                          "stages": [{"name": n, "ms": t / 1e3, "share": t / grand, "calls": calls[n]} for n, t in stages]}))
        return 0
    print(f"{'operator':40s} {'self ms':>10s} {'share':>7s} {'calls':>7s}")
    for n, t in rows:
        print(f"{n[:40]:40s} {t / 1e3:10.1f} {100 * t / grand:6.1f}% {calls[n]:7d}")
    print(f"{'total':40s} {grand / 1e3:10.1f}")
    if stages:
        print(f"\n{'trj stage (inclusive)':40s} {'ms':>10s} {'share':>7s} {'calls':>7s}")
        for n, t in stages:
            print(f"{n[:40]:40s} {t / 1e3:10.1f} {100 * t / grand:6.1f}% {calls[n]:7d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
