#!/usr/bin/env python3
"""trj side by side with the PyTorch peers, in one invocation on one machine (scripts/bench.sh
builds trj and runs this). Every figure comes from a process this script starts and times:

  retarget   `trj retarget` of a built-in motion onto MESH (a model at the authors' release
             sizes, configs/paper/trj.json, random weights after one training step) against
             ../shared/bench/peer_trj_forward.py --hugetlb (the plain PyTorch port, glibc huge
             pages: the faster of its two allocators), same mesh, frames and thread counts;
             frames/s, the ratio to the peer, the share of the machine's limit (below), peak RSS.
  limit      ../shared/bench/matmul_limit.py: the best GFLOP/s of a bare GEMM on each of the
             networks' layer shapes; trj's limit in frames/s is one frame's GEMM work after the
             first-layer splits (f_P's layers 2-4 and f_R's layers 2-3 on F rows) at those rates.
  train      build/benchmarks/train_step_timing (trj's trainer functions) against
             benchmarks/peer/train_step.py --hugetlb (plain PyTorch, the release's call pattern),
             one window of 32 frames, on MESH and on the demo's 508-face built-in body.
  memory     trj retarget's peak RSS for --long-frames (3,000) against --frames (300).
  latency    a new mesh's time to the first frame (`trj retarget --frames 1`, process start to
             exit): cold (empty feature cache) and again with the cache.
  batch      many built-in bodies (--batch-meshes of --batch-faces faces) with one motion:
             meshes/s with `--jobs 1` and with `--jobs` = the thread count.

Prints one table and writes the raw results (every child's own JSON, timings, the machine) to
benchmarks/results/<UTC time>.json unless --out says otherwise. Other processes' CPU time during
each measurement is recorded (from /proc/stat): a busy machine makes the figures meaningless.

  python3 benchmarks/bench.py [--mesh ../shared/data/meshes/human_man.obj] [--frames 300]
          [--long-frames 3000] [--threads 1,2] [--only retarget,limit,train,memory,latency,batch]
          [--trj build/trj] [--out FILE] [--quick]

--quick: 64 frames, no 3,000-frame run, 8 batch meshes, short peer runs: a check that everything
runs, not figures to quote. Exit codes: 0, 1 a child failed, 2 bad arguments or a missing file.
"""
import argparse
import datetime
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SHARED_BENCH = os.path.normpath(os.path.join(ROOT, "..", "shared", "bench"))
PEER_PYTHON = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable
SECTIONS = ("retarget", "limit", "train", "memory", "latency", "batch")


class ChildFailed(Exception):
    pass


def busy_cpu_seconds():
    try:
        with open("/proc/stat") as fh:
            v = [int(x) for x in fh.readline().split()[1:]]
        return (v[0] + v[1] + v[2] + v[5] + v[6] + (v[7] if len(v) > 7 else 0)) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return float("nan")


def spawn(cmd, env=None):
    """Runs cmd to completion; returns dict(stdout, stderr, wall, rss_mib, cpu, others_share)."""
    e = dict(os.environ)
    if env:
        e.update(env)
    ncpu = os.cpu_count() or 1
    t0, b0 = time.perf_counter(), busy_cpu_seconds()
    with tempfile.TemporaryFile("w+") as fo, tempfile.TemporaryFile("w+") as fe:
        p = subprocess.Popen(cmd, stdout=fo, stderr=fe, env=e, text=True)
        _, status, ru = os.wait4(p.pid, 0)
        p.returncode = os.waitstatus_to_exitcode(status)
        wall = time.perf_counter() - t0
        b1 = busy_cpu_seconds()
        fo.seek(0), fe.seek(0)
        out, err = fo.read(), fe.read()
    own = ru.ru_utime + ru.ru_stime
    others = max(0.0, (b1 - b0) - own) / max(1e-9, wall * ncpu)
    if p.returncode != 0:
        last = err.strip().splitlines()[-1] if err.strip() else ""
        raise ChildFailed(f"{' '.join(cmd)} exited with {p.returncode}: {last}")
    return {"stdout": out, "stderr": err, "wall_seconds": wall, "peak_rss_mib": ru.ru_maxrss / 1024.0,
            "cpu_seconds": own, "others_cpu_share": round(others, 3)}


def last_json(text):
    for line in reversed(text.strip().splitlines()):
        line = line.strip()
        if line.startswith("{"):
            return json.loads(line)
    raise ValueError("no JSON line in the output")


def gemm_gflop_per_frame(faces, posing=(512, 256, 128, 9), residual=(512, 256, 9)):
    """FLOPs of one frame's GEMMs after the first-layer splits (the layers after the first)."""
    f = sum(2 * a * b for a, b in zip(posing[:-1], posing[1:]))
    r = sum(2 * a * b for a, b in zip(residual[:-1], residual[1:]))
    return faces * (f + r) / 1e9


def limit_fps(limit_json, faces):
    """Frames/s if every GEMM of a frame (after the splits) ran at matmul_limit's best rate for
    its shape: f_P's 512x256, 256x128, 128x9 and f_R's 512x256, 256x9."""
    rates = {s["name"].split()[0]: s["mm_best_gflops"] for s in limit_json["shapes"]}
    parts = [("posing.fc2", 512, 256), ("posing.fc3", 256, 128), ("posing.fc4", 128, 9),
             ("residual.fc2", 512, 256), ("residual.fc3", 256, 9)]
    seconds = sum(2 * faces * k * n / 1e9 / rates[name] for name, k, n in parts)
    return 1.0 / seconds


class Bench:
    def __init__(self, a):
        self.a = a
        self.trj = os.path.abspath(a.trj)
        self.timing = os.path.join(os.path.dirname(self.trj), "benchmarks", "train_step_timing")
        self.tmp = tempfile.mkdtemp(prefix="trj-bench-")
        self.results = {"machine": self.machine(), "settings": vars(a).copy(), "sections": {}}

    def machine(self):
        model = ""
        try:
            with open("/proc/cpuinfo") as fh:
                for line in fh:
                    if line.startswith("model name"):
                        model = line.split(":", 1)[1].strip()
                        break
        except OSError:
            pass
        return {"cpus": os.cpu_count(), "cpu_model": model, "platform": platform.platform(),
                "python": platform.python_version(),
                "utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")}

    def say(self, text):
        print(f"[bench {time.strftime('%H:%M:%S')}] {text}", file=sys.stderr, flush=True)

    def trj_cmd(self, threads, *args):
        return [self.trj, "--threads", str(threads), "-q"] + list(args)

    def checkpoint(self):
        """A model at the release's sizes: one training step on a tiny built-in dataset."""
        path = os.path.join(self.tmp, "model", "checkpoints", "best.pt")
        if os.path.exists(path):
            return path
        data = os.path.join(self.tmp, "data")
        spawn(self.trj_cmd(os.cpu_count(), "make-dataset", "--config", os.path.join(ROOT, "configs/dataset-demo.json"),
                           "--out", data, "--set", "builtin.train_subjects=1", "--set", "builtin.test_subjects=1",
                           "--set", 'builtin.categories=["walk"]', "--set", "builtin.frames=32"))
        spawn(self.trj_cmd(os.cpu_count(), "train", "--config", os.path.join(ROOT, "configs/paper/trj.json"),
                           "--set", "data.dataset=" + data, "--set", "max_steps=1", "--out", os.path.join(self.tmp, "model")))
        return path

    def retarget(self, threads, frames, mesh=None, extra=(), env=None, out=None):
        out = out or os.path.join(self.tmp, f"retarget-{threads}-{frames}")
        shutil.rmtree(out, ignore_errors=True)
        mesh = mesh or self.a.mesh
        r = spawn(self.trj_cmd(threads, "retarget", "--checkpoint", self.checkpoint(), "--motion", "walk",
                               "--frames", str(frames), "--mesh", mesh, "--out", out,
                               "--set", "outputs.gltf=false", "--set", "outputs.preview=false", *extra), env=env)
        stem = os.path.splitext(os.path.basename(mesh))[0]
        with open(os.path.join(out, stem, "summary.json")) as fh:
            s = json.load(fh)
        r["summary_timings"] = s["timings_seconds"]
        r["frames_per_second"] = s["timings_seconds"]["frames_per_second"]
        r["faces"] = s["faces"]
        del r["stdout"]
        return r

    def peer_forward(self, threads, frames):
        cmd = [PEER_PYTHON, os.path.join(SHARED_BENCH, "peer_trj_forward.py"), "--mesh", self.a.mesh,
               "--frames", str(frames), "--threads", str(threads), "--hugetlb"]
        r = spawn(cmd)
        r["peer"] = last_json(r.pop("stdout"))
        r["frames_per_second"] = r["peer"]["frames_per_second"]
        return r

    # ---- sections ----
    def section_retarget(self):
        rows = []
        for t in self.a.threads:
            self.say(f"retarget: trj, {t} thread(s), {self.a.frames} frames")
            mine = self.retarget(t, self.a.frames)
            self.say(f"retarget: peer --hugetlb, {t} thread(s)")
            peer = self.peer_forward(t, self.a.frames)
            rows.append({"threads": t, "trj": mine, "peer": peer})
        return rows

    def section_limit(self):
        self.say("matmul limit")
        faces = self.faces()
        cmd = [PEER_PYTHON, os.path.join(SHARED_BENCH, "matmul_limit.py"), "--threads", ",".join(map(str, self.a.threads)),
               "--faces", str(faces)]
        if self.a.quick:
            cmd += ["--min-seconds", "0.2", "--min-reps", "1"]
        r = spawn(cmd)
        per = [json.loads(l) for l in r.pop("stdout").strip().splitlines() if l.startswith("{")]
        return {"faces": faces, "runs": per, "others_cpu_share": r["others_cpu_share"],
                "limit_fps": {str(p["threads"]): limit_fps(p, faces) for p in per},
                "gemm_gflop_per_frame": gemm_gflop_per_frame(faces)}

    def section_train(self):
        body = os.path.join(self.tmp, "body508.obj")
        spawn(self.trj_cmd(1, "make-mesh", "body", "--faces", "508", "--out", body))
        t = max(self.a.threads)
        steps = "2" if self.a.quick else "3"
        rows = []
        for mesh in (body, self.a.mesh):
            self.say(f"train step: trj, {os.path.basename(mesh)}, {t} thread(s)")
            mine = spawn([self.timing, "--mesh", mesh, "--threads", str(t), "--steps", steps, "--warmup", "1"])
            mine["result"] = last_json(mine.pop("stdout"))
            self.say(f"train step: peer --hugetlb, {os.path.basename(mesh)}")
            peer = spawn([PEER_PYTHON, os.path.join(HERE, "peer", "train_step.py"), "--mesh", mesh, "--threads", str(t),
                          "--steps", steps, "--warmup", "1", "--hugetlb"])
            peer["result"] = last_json(peer.pop("stdout"))
            rows.append({"mesh": mesh, "threads": t, "trj": mine, "peer": peer})
        return rows

    def section_memory(self):
        t = max(self.a.threads)
        # The short run is the retarget section's at the same threads, when it ran.
        done = {r["threads"]: r["trj"] for r in self.results["sections"].get("retarget", [])}
        out = {}
        for frames in (self.a.frames, self.a.long_frames):
            if frames == self.a.frames and t in done:
                out[str(frames)] = done[t]
                continue
            self.say(f"memory: trj retarget, {frames} frames, {t} thread(s)")
            out[str(frames)] = self.retarget(t, frames)
        return out

    def section_latency(self):
        t = max(self.a.threads)
        cache = os.path.join(self.tmp, "feature-cache")
        shutil.rmtree(cache, ignore_errors=True)
        out = {}
        for name in ("cold", "cached"):
            self.say(f"latency: new mesh, {name}")
            out[name] = self.retarget(t, 1, env={"TRJ_CACHE_DIR": cache}, out=os.path.join(self.tmp, "latency-" + name))
        return out

    def section_batch(self):
        n, faces = self.a.batch_meshes, self.a.batch_faces
        folder = os.path.join(self.tmp, "batch-meshes")
        os.makedirs(folder, exist_ok=True)
        for k in range(n):
            path = os.path.join(folder, f"body{k:03d}.obj")
            if not os.path.exists(path):
                spawn(self.trj_cmd(1, "make-mesh", "body", "--faces", str(faces), "--seed", str(2000 + k), "--out", path))
        t = max(self.a.threads)
        cache = os.path.join(self.tmp, "batch-cache")
        out = {}
        for jobs in sorted({1, t}):
            shutil.rmtree(cache, ignore_errors=True)  # every run sees new meshes
            self.say(f"batch: {n} meshes, --jobs {jobs}")
            dest = os.path.join(self.tmp, f"batch-out-{jobs}")
            shutil.rmtree(dest, ignore_errors=True)
            r = spawn(self.trj_cmd(t, "retarget", "--checkpoint", self.checkpoint(), "--motion", "walk", "--frames",
                                   str(self.a.batch_frames), "--mesh", os.path.join(folder, "*.obj"), "--out", dest,
                                   "--jobs", str(jobs), "--set", "outputs.gltf=false", "--set", "outputs.preview=false"),
                      env={"TRJ_CACHE_DIR": cache})
            del r["stdout"]
            r["meshes_per_second"] = n / r["wall_seconds"]
            out[str(jobs)] = r
        return {"meshes": n, "faces": faces, "frames": self.a.batch_frames, "runs": out}

    def faces(self):
        with open(self.a.mesh) as fh:
            count = 0
            for line in fh:
                if line.startswith("f "):
                    count += len(line.split()) - 3  # fan-split polygons
        return count

    def run(self):
        for name in self.a.only:
            t0 = time.perf_counter()
            self.results["sections"][name] = getattr(self, "section_" + name)()
            self.say(f"{name}: {time.perf_counter() - t0:.0f} s")
        return self.results


def table(res):
    s = res["sections"]
    lines = []

    def header(*columns):
        lines.extend(["", "| " + " | ".join(columns) + " |", "|" + " --- |" * len(columns)])

    m = res["machine"]
    lines.append(f"trj benchmarks, {m['utc']}, {m['cpus']} CPUs ({m['cpu_model']})")
    lim = s.get("limit", {}).get("limit_fps", {})
    if "retarget" in s:
        header("retarget", "trj frames/s", "peer frames/s (huge pages)", "trj / peer", "limit frames/s", "trj / limit",
               "trj peak RSS", "peer peak RSS")
        for r in s["retarget"]:
            mine, peer = r["trj"]["frames_per_second"], r["peer"]["frames_per_second"]
            limit = lim.get(str(r["threads"]))
            lines.append(f"| {r['threads']} thread(s), {r['trj']['faces']} faces | {mine:.1f} | {peer:.1f} | {mine / peer:.2f}x | "
                         + (f"{limit:.1f} | {mine / limit:.0%}" if limit else "- | -")
                         + f" | {r['trj']['peak_rss_mib']:.0f} MiB | {r['peer']['peak_rss_mib']:.0f} MiB |")
    if "limit" in s:
        for p in s["limit"]["runs"]:
            lines.append(f"matmul limit, {p['threads']} thread(s): best GEMM {p['big_gemm_gflops']:.0f} GFLOP/s; "
                         f"trj's frame ({s['limit']['gemm_gflop_per_frame']:.2f} GFLOP after the splits) at the shapes' "
                         f"best rates: {s['limit']['limit_fps'][str(p['threads'])]:.1f} frames/s")
        # The probe's rates are a per-layer schedule's (each product shared by all threads);
        # trj's blocked MLPs (nn/fused.hpp) keep each core on its own rows, bounded by
        # the cores' count times the 1-thread rate instead.
        one = s["limit"]["limit_fps"].get("1")
        for p in s["limit"]["runs"]:
            if one and p["threads"] > 1:
                lines.append(f"independent cores, {p['threads']} threads ({p['threads']} x the 1-thread rate): "
                             f"{p['threads'] * one:.1f} frames/s")
    if "train" in s:
        header("training step (32 frames, release sizes)", "trj s/step (mean, best)", "peer s/step (huge pages; mean, best)",
               "peer / trj (mean; best)", "trj peak RSS", "peer peak RSS")
        for r in s["train"]:
            a, b = r["trj"]["result"], r["peer"]["result"]
            ta, tb = a["seconds_per_step"]["mean"], b["seconds_per_step"]["mean"]
            ma, mb = a["seconds_per_step"]["min"], b["seconds_per_step"]["min"]
            lines.append(f"| {a['faces']} faces, {r['threads']} thread(s) | {ta:.3f}, {ma:.3f} | {tb:.3f}, {mb:.3f} | "
                         f"{tb / ta:.2f}x; {mb / ma:.2f}x | "
                         f"{r['trj']['peak_rss_mib']:.0f} MiB | {r['peer']['peak_rss_mib']:.0f} MiB |")
    if "memory" in s:
        ks = sorted(s["memory"], key=int)
        a, b = s["memory"][ks[0]], s["memory"][ks[-1]]
        lines.append("")
        lines.append(f"retarget peak RSS: {ks[0]} frames {a['peak_rss_mib']:.0f} MiB, {ks[-1]} frames {b['peak_rss_mib']:.0f} MiB "
                     f"(ratio {b['peak_rss_mib'] / a['peak_rss_mib']:.2f}; {b['frames_per_second']:.1f} frames/s)")
    if "latency" in s:
        c, w = s["latency"]["cold"], s["latency"]["cached"]
        lines.append(f"new mesh to first frame: cold {c['wall_seconds']:.2f} s (mesh preparation "
                     f"{c['summary_timings']['mesh_preparation']:.2f} s), with the cache {w['wall_seconds']:.2f} s "
                     f"({w['summary_timings']['mesh_preparation']:.2f} s)")
    if "batch" in s:
        b = s["batch"]
        runs = ", ".join(f"--jobs {j}: {r['meshes_per_second']:.2f} meshes/s ({r['wall_seconds']:.1f} s)"
                         for j, r in sorted(b["runs"].items(), key=lambda kv: int(kv[0])))
        lines.append(f"batch: {b['meshes']} bodies of {b['faces']} faces, {b['frames']} frames each: {runs}")
    shares = []
    def collect(x):
        if isinstance(x, dict):
            if "others_cpu_share" in x:
                shares.append(x["others_cpu_share"])
            for v in x.values():
                collect(v)
        elif isinstance(x, list):
            for v in x:
                collect(v)
    collect(s)
    if shares:
        lines.append(f"other processes' CPU share during the runs: at most {max(shares):.0%}")
        if max(shares) > 0.1:
            lines.append("warning: other processes used more than 10% of the CPU during a measurement: "
                         "these figures are not ones to quote (run on an idle machine)")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mesh", default=os.path.normpath(os.path.join(ROOT, "..", "shared", "data", "meshes", "human_man.obj")))
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--long-frames", type=int, default=3000)
    ap.add_argument("--threads", default=None, help="comma-separated (default 1 and all cores)")
    ap.add_argument("--only", default=",".join(SECTIONS), help="sections to run, comma-separated: " + ",".join(SECTIONS))
    ap.add_argument("--batch-meshes", type=int, default=50)
    ap.add_argument("--batch-faces", type=int, default=2000)
    ap.add_argument("--batch-frames", type=int, default=120)
    ap.add_argument("--trj", default=os.path.join(ROOT, "build", "trj"))
    ap.add_argument("--out", default=None, help="raw results (default benchmarks/results/<UTC time>.json)")
    ap.add_argument("--quick", action="store_true", help="a short check that everything runs (figures not to quote)")
    a = ap.parse_args()
    a.threads = sorted({1, os.cpu_count() or 1}) if a.threads is None else sorted({int(x) for x in a.threads.split(",") if x})
    a.only = [x for x in a.only.split(",") if x]
    bad = [x for x in a.only if x not in SECTIONS]
    if bad or not a.threads or min(a.threads) < 1:
        print(f"bench: bad --only or --threads ({', '.join(bad) or a.threads})", file=sys.stderr)
        return 2
    if a.quick:
        a.frames, a.long_frames, a.batch_meshes, a.batch_frames = 64, 128, min(a.batch_meshes, 8), 32
    for path, what in ((a.mesh, "mesh"), (a.trj, "trj executable")):
        if not os.path.exists(path):
            print(f"bench: {path}: no such {what} (--mesh / --trj)", file=sys.stderr)
            return 2
    needs_peer = {"retarget", "limit", "train"} & set(a.only)
    if needs_peer and not os.path.isdir(SHARED_BENCH):
        print(f"bench: {SHARED_BENCH}: the PyTorch peers are not there (run with --only memory,latency,batch)", file=sys.stderr)
        return 2
    b = Bench(a)
    try:
        res = b.run()
    except ChildFailed as e:
        print(f"bench: {e}", file=sys.stderr)
        return 1
    finally:
        shutil.rmtree(b.tmp, ignore_errors=True)
    out = a.out or os.path.join(ROOT, "benchmarks", "results",
                                datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%dT%H%M%SZ") + ".json")
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    tmp = out + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(res, fh, indent=1)
        fh.write("\n")
    os.replace(tmp, out)
    text = table(res)
    print(text)
    print(f"\nraw results: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
