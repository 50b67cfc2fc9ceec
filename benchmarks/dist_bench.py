#!/usr/bin/env python3
"""Data-parallel training and parallel experiment jobs on one machine (docs/distributed.md).

  train      `trj train` of the demo's TRJ (configs/demo.json, 508-face built-in bodies, windows
             of 32 frames, a step through up to 4 windows of each of its sequences) with
             batch_sequences B = 2: one process on 1 thread, then `--nproc 2` (2 ranks, 1 thread
             each). Steps/s and sequences/s, and rank 0's all-reduce per step (MB and ms: what
             a user needs to estimate scaling to machines that talk over a real network).
             For reference, B = 1 on 1 thread.
  experiment `trj experiment` of two independent trainings of the same cost (configs/demo-njf.json
             and configs/demo-njf-more.json, NJF(M_t) at the demo's sizes, 1,000 steps each, one
             motion) on 2 threads: jobs 1 (one training
             at a time on 2 threads) against jobs 2 (both at once, 1 thread each).

Prints a table; raw results to benchmarks/results/dist-<UTC time>.json (or --out).

  python3 benchmarks/dist_bench.py [--trj build/trj] [--steps 40] [--experiment-steps 1000] [--only train|experiment]
"""
import argparse
import datetime
import json
import os
import re
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench import ROOT, ChildFailed, spawn  # noqa: E402


def train(trj, tmp, data, name, threads, batch, steps, nproc=1):
    out = os.path.join(tmp, name)
    result = os.path.join(tmp, name + ".json")
    cmd = [trj, "-q", "--threads", str(threads), "train", "--config", os.path.join(ROOT, "configs", "demo.json"),
           "--set", "data.dataset=" + data, "--set", f"batch_sequences={batch}", "--set", f"max_steps={steps}",
           "--set", "checkpoint_every=1000000", "--set", "wks_cache=false", "--out", out, "--result", result]
    if nproc > 1:
        cmd[5:5] = ["--nproc", str(nproc)]
    run = spawn(cmd)
    with open(result) as fh:
        r = json.load(fh)
    row = {"name": name, "threads": threads, "batch_sequences": batch, "ranks": nproc, "steps": r["steps"],
           "train_seconds": r["seconds"], "wall_seconds": run["wall_seconds"], "others_cpu_share": run["others_cpu_share"],
           "steps_per_second": r["steps"] / r["seconds"], "sequences_per_second": r["steps"] * batch / r["seconds"]}
    m = re.search(r"rank 0: all-reduce of the gradients ([\d.]+) MB in ([\d.]+) calls, ([\d.]+) ms a step",
                  run["stderr"])
    if m:
        row.update({"allreduce_mb_per_step": float(m.group(1)), "allreduce_calls_per_step": float(m.group(2)),
                    "allreduce_ms_per_step": float(m.group(3))})
    return row


def experiment(trj, tmp, jobs, steps):
    out = os.path.join(tmp, f"experiment-jobs{jobs}")
    cfg = {"out": out, "dataset_config": os.path.join(ROOT, "configs", "dataset-demo.json"),
           "dataset_set": ["builtin.categories=[\"jump\"]"],
           "train_configs": [os.path.join(ROOT, "configs", "demo-njf.json"),
                             os.path.join(ROOT, "configs", "demo-njf-more.json")],
           "names": ["NJF(M_t) a", "NJF(M_t) b"], "train_set": [f"max_steps={steps}", "wks_cache=false"], "jobs": jobs}
    path = os.path.join(tmp, f"experiment-jobs{jobs}.json")
    with open(path, "w") as fh:
        json.dump(cfg, fh)
    run = spawn([trj, "-q", "--threads", "2", "experiment", "--config", path])
    return {"jobs": jobs, "wall_seconds": run["wall_seconds"], "others_cpu_share": run["others_cpu_share"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trj", default=os.path.join(ROOT, "build", "trj"))
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--experiment-steps", type=int, default=1000)
    ap.add_argument("--only", choices=("train", "experiment"), help="run one part")
    ap.add_argument("--out")
    a = ap.parse_args()
    if not os.path.exists(a.trj):
        print(f"dist_bench: {a.trj}: no such binary (build trj first)", file=sys.stderr)
        return 2
    res = {"machine": {"cpus": os.cpu_count()}, "train": [], "experiment": []}
    with tempfile.TemporaryDirectory(prefix="trj-dist-bench-") as tmp:
        data = os.path.join(tmp, "data")
        spawn([a.trj, "-q", "make-dataset", "--config", os.path.join(ROOT, "configs", "dataset-demo.json"), "--out", data])
        try:
            for name, threads, batch, nproc in () if a.only == "experiment" else (("B1-1thread", 1, 1, 1), ("B2-1process-1thread", 1, 2, 1),
                                                ("B2-2ranks-1thread-each", 2, 2, 2)):
                print(f"dist_bench: train {name}", file=sys.stderr)
                res["train"].append(train(a.trj, tmp, data, name, threads, batch, a.steps, nproc))
            for jobs in () if a.only == "train" else (1, 2):
                print(f"dist_bench: experiment jobs {jobs}", file=sys.stderr)
                res["experiment"].append(experiment(a.trj, tmp, jobs, a.experiment_steps))
        except ChildFailed as e:
            print(f"dist_bench: {e}", file=sys.stderr)
            return 1
    stamp = datetime.datetime.utcnow().strftime("%Y%m%dT%H%M%SZ")
    out = a.out or os.path.join(ROOT, "benchmarks", "results", f"dist-{stamp}.json")
    os.makedirs(os.path.dirname(out), exist_ok=True)
    with open(out, "w") as fh:
        json.dump(res, fh, indent=1)
    if res["train"]:
        print("| training (demo TRJ, 508 faces) | threads | ranks | sequences a step | steps/s | sequences/s | "
              "all-reduce MB/step | all-reduce ms/step | others' CPU |")
        print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in res["train"]:
        mb = r.get("allreduce_mb_per_step")
        ms = r.get("allreduce_ms_per_step")
        print(f"| {r['name']} | {r['threads']} | {r['ranks']} | {r['batch_sequences']} | {r['steps_per_second']:.2f} | "
              f"{r['sequences_per_second']:.2f} | {'-' if mb is None else f'{mb:.2f}'} | "
              f"{'-' if ms is None else f'{ms:.1f}'} | {r['others_cpu_share']:.0%} |")
    if res["experiment"]:
        e1, e2 = res["experiment"]
        print(f"\nexperiment, two trainings of {a.experiment_steps} steps and their evaluation, 2 threads: "
              f"jobs 1 {e1['wall_seconds']:.1f} s, jobs 2 {e2['wall_seconds']:.1f} s "
              f"({e1['wall_seconds'] / e2['wall_seconds']:.2f}x)")
    print(f"raw results: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
