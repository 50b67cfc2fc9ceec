#!/usr/bin/env python3
"""Plain PyTorch (CPU) training step of trj's TRJ model at the sizes of configs/paper/trj.json
(the authors' release sizes, src/trj/config/model_config.hpp defaults): the timing peer for
trj's own C++ training step (src/trj/train/trainer.cpp: forwardWindow, windowLoss,
optimizerStep). Weights are random, poses and targets random but plausible: only cost matters.

Two modes compute the same function (same parameters, same math, equal to float rounding:
--check-modes) in two call patterns, so one can tell the algorithm's gain from the
implementation's:
  --mode plain (default): as the authors' release and a plain PyTorch port run it, like the
      forward-only peer ../shared/bench/peer_trj_forward.py: every network on the
      concatenation of its inputs for every face (and frame), JacFC recomputed wherever the
      release calls it, the residual network once per Euler step, one multi-column Poisson
      solve per window. This is the peer.
  --mode split: trj's algorithm (src/trj/nn/posing.cpp, residual.cpp) in plain PyTorch: the
      first layers of f_P and f_R split into per-face and per-frame parts, broadcast-added,
      and f_R evaluated for all W frames in one batch, Euler as a cumsum.
Only f_P and f_R (and the Euler loop) differ between the modes; everything else below is
shared.

One step = one window of W = --frames (default 32) frames on one mesh (F faces, V vertices):

  per mesh, once, outside the timing (as trj's buildMeshFeatures / PoissonSolver):
    G (3F x V) gradient operator, M = diag(face areas x 3), L = G^T M G (symmetrised), one
    vertex pinned per connected component, L factorised once (double); A = R G^T M;
    J0 = I - n n^T (F, 9); [centroid - vertex mean | unit normal] (F, 6); WKS (50 eigenpairs
    of L phi = lambda M_v phi on the unit-area mesh, 100 energies, per-face mean); face
    areas; targets X^GT (W, V, 3) centred per component and J^GT = G X^GT (W, F, 9).
  the step (timed):
    zero_grad (counted in "optimizer")
    forward:
      JacFC(J0)  9 -> 64 -> 32 (ReLU after both)                                 per face
      C = [face MLP 6 -> 128 -> 128 -> 128 -> 32 (ReLU after all) | WKS 100]     per face
      f_P: [JacFC(J0) 32 | C 132 | pose 69] = 233 -> 512 -> 256 -> 128 -> 9; J^P = J0 + f_P
           (W, F, 9)
           plain: J0 repeated to (W, F, 9), JacFC on those W*F rows, the concatenation
             [JacFC(J0) | C | pose] materialised as (W*F) x 233, then the whole MLP on it
           split: W_a JacFC(J0) + W_c C + b once per face, W_p pose once per frame,
             broadcast-added to (W, F, 512), then ReLU and the rest per face and frame
      A^P over J^P (F, W, 9) with the window's times, A^R over the previous window's J^R
           (first window: J0 repeated): tokens = J + Linear(9 -> 9)(sin/cos(t), 4 freq.);
           only the first token's query; 2 heads x 32-d q/k/v; softmax; dropout 0.1
           (training mode); out 64 -> 9; post-norm LayerNorm(9); feed-forward 9 -> 32 -> 9;
           LayerNorm(9); two separate encoders, trained end to end (not detached)
      BetaFC: 16 betas -> sin/cos (2 freq.) 80 -> 64 -> 32 (ReLU after both)
      f_R: [JacFC(J0) | JacFC(E^P) | JacFC(E^R) | BetaFC 32 | sin/cos(t) 13] = 141 -> 512
           -> 256 -> 9, evaluated W times per window, at t_k = k dt, k = 0 .. W-1, dt = 1/30 s;
           f_R reads only t besides the per-window encodings (not J^R itself)
      Euler: J^R_{k+1} = J^R_k + dt f_R(t_k): frames 0 .. W-1 read J^R_0 .. J^R_{W-1}, and
           J^R_W (after the W-th step) is carried to the next window's start (J^R_0 = 0 at
           the sequence's start), as trj's residual.cpp
           plain: torchdiffeq's fixed-grid Euler over t_0 .. t_W: W steps in sequence, each
             one f_R call on the concatenation (F x 141) for the F faces, JacFC(J0),
             JacFC(E^P), JacFC(E^R) and BetaFC recomputed inside every call (as the
             release's f_R forward); W-1 steps reach the window's frames, the W-th only the
             carried J^R_W, which this window's loss does not read (no backward through it).
             (peer_trj_forward.py takes W-1 steps and carries J^R_{W-1}, as the release
             does; W here keeps the math identical to trj's and to --mode split.)
           split: first layer split (per face and window once, t per frame), f_R for all W
             frames in one batch of (W, F, 512) rows, J^R_k = J^R_0 + dt sum_{j<k} f_R(t_j)
             as a cumsum, J^R_W = J^R_0 + dt sum_j f_R(t_j); JacFC(J0) recomputed here, as
             trj does
      J = J^P + J^R; X = Poisson(J): b = A vec(J) for the 3W columns, one multi-column
           solve with the factor, pinned vertices re-inserted, each component centred
      loss = mean |X - X^GT|^2 (sum over xyz) + 0.05 mean |J - J^GT|^2 (sum over 9)
           + 1.0 L_beta; L_beta = mean (beta' - beta)^2, beta' from the beta-predictor
           (the face MLP run again, its features detached; 132 -> 128 -> 128 per face, ReLU,
           area-weighted mean, 128 -> 128 -> 64 -> 16): trj computes it by default
           (model.beta_predictor true, loss.beta_weight 1.0)
      loss.item() and L_vertex.item(), as the trainer reads them every step
    backward: loss.backward(); through the solve as the adjoint: g centred per
           component, pinned rows dropped, A^T L^-1 g with the same factor
    optimizer: every gradient checked finite, Adam (lr 1e-3, betas 0.9/0.999, eps 1e-8,
           no weight decay, single-tensor path), every parameter checked finite; the carried
           state (J^R at the next window's start, A^R's next tokens) detached
Parameters: 605,410 (pose 69), independent of the mesh. The same construction at trj's demo
sizes (posing 256-128-64, residual 256-128) gives 285,922, the count `trj export-model`
reports for runs/demo/demo-hop (trj has no cheap way to print the paper config's count).

Output: ONE JSON line on stdout: mode (plain or split), faces, vertices, components, frames, threads, hugetlb,
seconds_per_step {mean, min} over --steps timed steps after --warmup untimed ones,
seconds_per_stage {forward, backward, optimizer} (means; forward includes the loss,
optimizer includes zero_grad), parameters, peak_rss_mib (ru_maxrss), setup_seconds,
poisson_identity_rel_error (J = G X0 solved back to X0), losses (total, every step) and
loss_parts (vertex, jacobian, beta at the first and last step). Exit code 2 with one line on
stderr for a bad argument or an unreadable or invalid mesh; 1 without numpy/scipy/torch
(it re-runs itself under /usr/bin/python3, Debian's, when the python3 on PATH lacks them);
3 for a non-finite loss, gradient or parameter.

--check-modes runs no timing: with the same weights, data and dropout masks it runs one
forward and backward in each mode at the sequence's start, then again from split's carried
state (non-zero J^R_0, A^R over J^R), in float32 and on a float64 copy of the model and data,
and compares the losses, every parameter's gradient (max |diff| / max |grad| per tensor and
over all; the key projections' biases, whose gradient is zero analytically, against the
global gradient scale) and the carried state (J^R_W and A^R's next tokens). One JSON line
("check": "modes", the numbers, the tolerances, "passed"); exit 0 if they agree, 1 if not.
float32 agrees to rounding (sums in another order, e.g. the first layer's bias gradient over
W*F rows against W x F), float64 to ~1e-15: on the 508-face body (`trj make-mesh body
--faces 508`) float32 loss 0 and gradients 8e-8 (worst tensor 3e-5), float64 <= 5e-15.

  python3 benchmarks/peer/train_step.py --mesh OBJ [--mode plain|split] [--threads N]
          [--hugetlb] [--steps K] [--warmup W] [--frames 32] [--pose-dim 69] [--seed 0]
          [--restart-sequence] [--check-modes]

Where this knowingly differs from trj's C++ training step:
  - Call pattern: --mode plain (the default) runs f_P and f_R as the release does (above),
    not as trj does; --mode split is trj's call pattern.
  - Allocator: trj installs a caching CPU allocator (nn/runtime.cpp: freed blocks of
    >= 1 MiB kept, up to 8 GiB, and handed out again), so after the first step its large
    activations cost no page faults; here PyTorch's default CPU allocator over glibc malloc
    maps and unmaps them every step (first touch ~11-15 us per 4 KiB page on these
    machines). --hugetlb re-executes this script with GLIBC_TUNABLES=glibc.malloc.hugetlb=1
    (transparent huge pages for malloc): on human_man.obj at 1 thread it cut the step from
    ~55 s to ~14 s here (measured with what is now --mode split, the only mode then); it is
    not the same as a cache (pages are still mapped afresh).
  - Poisson factor: scipy's SuperLU (splu, MMD on A^T + A, SymmetricMode, no pivoting) in
    place of Eigen's SimplicialLDLT (AMD ordering): the same solution, a different fill and
    an LU's two triangular factors. The solves run on one thread here; trj splits the 3W
    columns over its worker threads when --threads > 1. The layout copies around the solve
    are numpy's instead of trj's loops.
  - Python: the interpreter and a Python autograd.Function for the solve add a small fixed
    overhead per op that trj's C++ does not have (LibTorch 1.13.1 underneath in both, same
    kernels, same OpenBLAS).
  - Data: random poses (0.3 N(0,1), 69 values = 23 joints x 3 Euler angles, SMPL's tree, as
    data/general has; --pose-dim for another skeleton), betas N(0,1) (16), and a smooth
    random deformation of the rest mesh as X^GT, instead of a dataset's window; the same
    window every step. The trainer's data bookkeeping (views of prepared tensors, metrics
    log line, progress bar, checkpoints every 500 steps, the per-epoch plateau schedule) is
    not run; beta_noise / beta_dropout are off by default in trj too.
  - State: by default the state is carried from step to step, detached, as the trainer
    carries it between the windows of a sequence (the first warm-up step starts the
    sequence: A^R reads J0 repeated); --restart-sequence starts a sequence every step, as
    benchmarks/bench_train_step.cpp does. The cost is the same either way.
  - WKS (outside the timing): ARPACK shift-invert (scipy eigsh with SuperLU) instead of
    Spectra with LDL^T; the same eigenpairs to solver tolerance. No disk cache.
  - Mesh: OBJ read here (polygons fan-split); degenerate faces are refused (exit 2), as
    trj's PoissonSolver refuses them; no repair.
"""
import argparse
import json
import math
import os
import resource
import sys
import time

PROG = "train_step.py"


def fail(msg, code=2):
    print(f"{PROG}: error: {' '.join(str(msg).split())}", file=sys.stderr)
    sys.exit(code)


class OneLineParser(argparse.ArgumentParser):
    def error(self, message):
        fail(message)


def parse_args(argv):
    ap = OneLineParser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mesh", required=True, help="triangle mesh (OBJ)")
    ap.add_argument("--threads", type=int, default=None, help="intra-op threads (default: all cores, as trj)")
    ap.add_argument("--hugetlb", action="store_true",
                    help="re-run with GLIBC_TUNABLES=glibc.malloc.hugetlb=1 (transparent huge pages for malloc)")
    ap.add_argument("--steps", type=int, default=5, help="timed steps (default 5)")
    ap.add_argument("--warmup", type=int, default=1, help="untimed steps first (default 1)")
    ap.add_argument("--frames", type=int, default=32, help="frames per window (default 32, trj's model.window)")
    ap.add_argument("--pose-dim", type=int, default=69, help="pose values per frame (default 69: 23 joints x 3)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--mode", choices=("plain", "split"), default="plain",
                    help="plain (default): every network on the concatenation of its inputs, f_R once per Euler "
                         "step, as the release; split: trj's algorithm (split first layers, f_R batched over W)")
    ap.add_argument("--check-modes", action="store_true",
                    help="only compare the two modes (loss, gradients, carried state) on the same weights and "
                         "data; one JSON line, exit 0 if they agree, 1 if not")
    ap.add_argument("--restart-sequence", action="store_true",
                    help="start a new sequence every step (A^R reads J0, J^R starts at 0)")
    a = ap.parse_args(argv)
    if a.threads is None:
        a.threads = len(os.sched_getaffinity(0)) or 1
    if a.threads < 1:
        fail("--threads must be >= 1")
    if a.steps < 1:
        fail("--steps must be >= 1")
    if a.warmup < 0:
        fail("--warmup must be >= 0")
    if not 2 <= a.frames <= 1024:
        fail("--frames must be in [2, 1024] (trj's model.window range)")
    if a.pose_dim < 1:
        fail("--pose-dim must be >= 1")
    return a


def interpreter():
    """This Python if it has numpy, scipy and torch, else Debian's /usr/bin/python3 (their packages)."""
    import importlib.util
    if all(importlib.util.find_spec(m) is not None for m in ("numpy", "scipy", "torch")):
        return sys.executable
    debian = "/usr/bin/python3"
    if os.access(debian, os.X_OK) and os.path.realpath(sys.executable) != os.path.realpath(debian):
        return debian
    fail("needs numpy, scipy and torch (apt-get install python3-torch python3-scipy python3-numpy)", 1)


def reexec(wanted_hugetlb):
    """Re-runs this script under the interpreter that has the packages, with glibc's huge pages if asked."""
    exe, env = interpreter(), dict(os.environ)
    cur = env.get("GLIBC_TUNABLES", "")
    if wanted_hugetlb and "glibc.malloc.hugetlb=1" not in cur:
        env["GLIBC_TUNABLES"] = f"{cur}:glibc.malloc.hugetlb=1" if cur else "glibc.malloc.hugetlb=1"
    if exe != sys.executable or env != dict(os.environ):
        sys.stdout.flush()
        sys.stderr.flush()
        os.execve(exe, [exe, os.path.abspath(sys.argv[0])] + sys.argv[1:], env)


ARGS = parse_args(sys.argv[1:])
reexec(ARGS.hugetlb)
# Thread pools are sized when the libraries load: set them before the imports.
for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = str(ARGS.threads)

import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402
import scipy.sparse.csgraph as csgraph  # noqa: E402
import scipy.sparse.linalg as spla  # noqa: E402
import torch  # noqa: E402
import torch.nn as nn  # noqa: E402
import torch.nn.functional as Fn  # noqa: E402


# ----------------------------------------------------------------------------- mesh


def read_obj(path):
    try:
        with open(path, "r", errors="replace") as fh:
            lines = fh.read().splitlines()
    except OSError as e:
        fail(f"{path}: cannot read mesh: {e.strerror or e}")
    verts, faces = [], []
    for no, line in enumerate(lines, 1):
        s = line.split()
        if not s:
            continue
        if s[0] == "v":
            try:
                verts.append([float(x) for x in s[1:4]])
            except ValueError:
                fail(f"{path}:{no}: bad vertex line")
            if len(verts[-1]) != 3:
                fail(f"{path}:{no}: vertex needs 3 coordinates")
        elif s[0] == "f":
            idx = []
            for tok in s[1:]:
                try:
                    i = int(tok.split("/")[0])
                except ValueError:
                    fail(f"{path}:{no}: bad face index '{tok}'")
                i = len(verts) + i if i < 0 else i - 1
                if not 0 <= i < len(verts):
                    fail(f"{path}:{no}: face index out of range")
                idx.append(i)
            if len(idx) < 3:
                fail(f"{path}:{no}: face with fewer than 3 vertices")
            for k in range(1, len(idx) - 1):
                faces.append([idx[0], idx[k], idx[k + 1]])
    if not faces:
        fail(f"{path}: no faces (not an OBJ triangle mesh?)")
    V = np.asarray(verts, dtype=np.float64)
    F = np.asarray(faces, dtype=np.int64)
    if not np.isfinite(V).all():
        fail(f"{path}: non-finite vertex coordinates")
    return V, F


def face_geometry(V, F):
    p0, p1, p2 = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    cr = np.cross(p1 - p0, p2 - p0)
    twoA = np.linalg.norm(cr, axis=1)
    return (p0, p1, p2), cr, twoA


def gradient_operator(V, F):
    """3F x V; row 3f + c = component c of face f's gradient, sum_k u_k (n x e_k) / 2A."""
    p, cr, twoA = face_geometry(V, F)
    n = cr / twoA[:, None]
    nf = F.shape[0]
    rows, cols, vals = [], [], []
    base = 3 * np.arange(nf)
    for k in range(3):
        e = p[(k + 2) % 3] - p[(k + 1) % 3]
        g = np.cross(n, e) / twoA[:, None]
        for c in range(3):
            rows.append(base + c)
            cols.append(F[:, k])
            vals.append(g[:, c])
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(3 * nf, V.shape[0]))


def wks(V, F, L, eigenpairs=50, energies=100):
    """trj's waveKernelSignature (geometry/wks.cpp) with scipy: per-vertex (V, E)."""
    area = 0.5 * face_geometry(V, F)[2].sum()
    s = 1.0 / math.sqrt(area)  # unit area: L scales by s^0 (cotangent weights), M_v by s^2
    nv = V.shape[0]
    A = 0.5 * face_geometry(V * s, F)[2]
    Mv = np.zeros(nv)
    for k in range(3):
        np.add.at(Mv, F[:, k], A / 3.0)
    Mv = np.maximum(Mv, 1e-12 * Mv.max())
    want = min(eigenpairs, nv - 2)
    if want + 1 >= nv or want < 2:
        fail("mesh too small for Wave Kernel Signatures")
    isq = sp.diags(1.0 / np.sqrt(Mv))
    S = (isq @ L @ isq).tocsc()
    nev = min(nv - 2, want + 8)
    sigma = -1e-4 * S.diagonal().mean()
    vals, vecs = spla.eigsh(S, k=nev, sigma=sigma, which="LM", tol=1e-10, maxiter=5000)
    order = np.argsort(vals)[:want]
    vals, vecs = vals[order], isq @ vecs[:, order]
    keep = vals > 1e-8 * vals.max()
    if keep.sum() < 2:
        fail("mesh too small for Wave Kernel Signatures")
    logL = np.log(vals[keep])
    phi2 = vecs[:, keep] ** 2
    lo, hi = logL.min(), logL.max()
    delta = (hi - lo) / energies
    sig = 7.0 * delta
    e = np.linspace(lo + 2 * delta, hi - 2 * delta, energies) if energies > 1 else np.array([0.5 * (lo + hi)])
    g = np.exp(-((e[None, :] - logL[:, None]) ** 2) / (2 * sig * sig))
    g /= g.sum(0, keepdims=True)
    return phi2 @ g


class Mesh:
    """Everything trj's MeshFeatures and PoissonSolver hold for one rest mesh."""

    def __init__(self, V, F, path):
        self.V, self.F = V, F
        nv, nf = V.shape[0], F.shape[0]
        _, cr, twoA = face_geometry(V, F)
        area = 0.5 * twoA
        mean_area = area.mean()
        thr = 1e-12 * mean_area if np.isfinite(mean_area) and mean_area > 0 else 1e-30
        repeated = (F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 0] == F[:, 2])
        bad = int((~(area > thr) | repeated).sum())
        if bad:
            fail(f"{path}: {bad} degenerate (zero-area) faces; the Poisson solve needs them removed")
        self.nv, self.nf = nv, nf
        normals = cr / twoA[:, None]
        G = gradient_operator(V, F)
        Mdiag = np.repeat(area, 3)
        L = (G.T @ sp.diags(Mdiag) @ G).tocsr()
        L = 0.5 * (L + L.T)
        # Components: one pinned vertex each (the lowest index), as trj's connectedComponents.
        ei = np.concatenate([F[:, 0], F[:, 1]])
        ej = np.concatenate([F[:, 1], F[:, 2]])
        adj = sp.csr_matrix((np.ones(ei.size), (ei, ej)), shape=(nv, nv))
        ncomp, labels = csgraph.connected_components(adj, directed=False)
        _, reps = np.unique(labels, return_index=True)
        self.ncomp, self.labels = ncomp, labels
        sizes = np.bincount(labels, minlength=ncomp).astype(np.float64)
        self.comp_mean = sp.csr_matrix((1.0 / sizes[labels], (labels, np.arange(nv))), shape=(ncomp, nv))
        free = np.ones(nv, dtype=bool)
        free[reps] = False
        self.free = free
        GtM = (G.T @ sp.diags(Mdiag)).tocsr()
        self.A = GtM[free].tocsr()            # (V - C) x 3F
        self.At = self.A.T.tocsr()            # 3F x (V - C)
        Lr = L[free][:, free].tocsc()
        self.lu = spla.splu(Lr, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                            options=dict(SymmetricMode=True)) if Lr.shape[0] else None
        self.G = G
        # Network inputs.
        J0 = np.eye(3)[None] - normals[:, :, None] * normals[:, None, :]
        self.J0 = torch.from_numpy(J0.reshape(nf, 9)).float()
        cent = (V[F[:, 0]] + V[F[:, 1]] + V[F[:, 2]]) / 3.0 - V.mean(0)
        self.centroid_normal = torch.from_numpy(np.concatenate([cent, normals], 1)).float()
        W = wks(V, F, L)
        fw = (W[F[:, 0]] + W[F[:, 1]] + W[F[:, 2]]) / 3.0
        self.face_wks = torch.from_numpy(fw).float()
        self.face_areas = torch.from_numpy(area).float()
        self.rest_centred = self.centre_cols(V.copy())

    def centre_cols(self, X):
        """X (V, k): subtract each component's vertex mean, in place."""
        X -= (self.comp_mean @ X)[self.labels]
        return X

    def jacobians(self, X):
        """X (T, V, 3) -> (T, F, 9), J[d][c] = (G X)[3f + c, d]."""
        T = X.shape[0]
        cols = X.transpose(1, 0, 2).reshape(self.nv, 3 * T)
        GX = self.G @ cols  # (3F, 3T): [3f + c, 3t + d]
        return GX.reshape(self.nf, 3, T, 3).transpose(2, 0, 3, 1).reshape(T, self.nf, 9)

    # Solve and adjoint, in double, every frame and coordinate one column.
    def solve(self, Jd):
        """Jd (T, F, 3, 3) [t, f, d, c] -> X (T, V, 3), each component centred."""
        T = Jd.shape[0]
        Jcols = Jd.transpose(1, 3, 0, 2).reshape(3 * self.nf, 3 * T)
        Xcols = np.zeros((self.nv, 3 * T))
        if self.lu is not None:
            Xcols[self.free] = self.lu.solve(self.A @ Jcols)
        self.centre_cols(Xcols)
        X = np.ascontiguousarray(Xcols.reshape(self.nv, T, 3).transpose(1, 0, 2))
        if not np.isfinite(X).all():
            raise FloatingPointError("Poisson solve produced a non-finite vertex")
        return X

    def solve_adjoint(self, gX):
        """gX (T, V, 3) -> dL/dJ (T, F, 3, 3)."""
        T = gX.shape[0]
        g = self.centre_cols(gX.transpose(1, 0, 2).reshape(self.nv, 3 * T).copy())
        if self.lu is None:
            return np.zeros((T, self.nf, 3, 3))
        gcols = self.At @ self.lu.solve(np.ascontiguousarray(g[self.free]))  # (3F, 3T)
        return np.ascontiguousarray(gcols.reshape(self.nf, 3, T, 3).transpose(2, 0, 3, 1))


class PoissonSolve(torch.autograd.Function):
    @staticmethod
    def forward(ctx, J, mesh):
        ctx.mesh, ctx.dtype = mesh, J.dtype
        X = mesh.solve(J.detach().double().contiguous().numpy())
        return torch.from_numpy(X).to(J.dtype)

    @staticmethod
    def backward(ctx, g):
        gJ = ctx.mesh.solve_adjoint(g.detach().double().contiguous().numpy())
        return torch.from_numpy(gJ).to(ctx.dtype), None


# ----------------------------------------------------------------------------- networks


def sinusoidal(x, freqs):
    """x (..., n) -> (..., n (1 + 2 freqs)): x, sin(2^k pi x), cos(2^k pi x)."""
    parts = [x]
    for k in range(freqs):
        s = x * (math.pi * 2.0 ** k)
        parts += [torch.sin(s), torch.cos(s)]
    return torch.cat(parts, -1)


def fit_last(x, n):
    have = x.shape[-1]
    if have == n:
        return x
    if have > n:
        return x[..., :n]
    return torch.cat([x, x.new_zeros(x.shape[:-1] + (n - have,))], -1)


def init_linear(layer, gain=1.0):
    nn.init.xavier_normal_(layer.weight, gain)
    nn.init.zeros_(layer.bias)
    return layer


class Mlp(nn.Module):
    """trj's MlpImpl: Linear layers, ReLU between (and after the last if relu_at_end)."""

    def __init__(self, widths, output_gain=1.0, relu_at_end=False):
        super().__init__()
        n = len(widths) - 1
        self.layers = nn.ModuleList(
            init_linear(nn.Linear(widths[i], widths[i + 1]), output_gain if i == n - 1 else 1.0) for i in range(n))
        self.relu_at_end = relu_at_end

    def forward(self, x):
        return self.from_first(self.layers[0](x))

    def from_first(self, h):
        for layer in self.layers[1:]:
            h = layer(torch.relu(h))
        return torch.relu(h) if self.relu_at_end else h


class SplitInput:
    """W [a | b | ...] + bias as W_a a + W_b b + ..., each part at its own rate."""

    def __init__(self, layer, widths):
        self.layer, self.offsets, self.widths = layer, [], widths
        off = 0
        for w in widths:
            self.offsets.append(off)
            off += w
        assert off == layer.weight.shape[1]

    def part(self, i, x):
        return torch.matmul(x, self.layer.weight.narrow(1, self.offsets[i], self.widths[i]).t())

    def bias(self):
        return self.layer.bias


class JacobianEncoder(nn.Module):
    def __init__(self, heads=2, head_dim=32, feedforward=32, time_freqs=4, dropout=0.1):
        super().__init__()
        d, hd = 9, heads * head_dim
        self.H, self.D, self.tf, self.p = heads, head_dim, time_freqs, dropout
        self.time = init_linear(nn.Linear(1 + 2 * time_freqs, d))
        self.q = init_linear(nn.Linear(d, hd))
        self.k = init_linear(nn.Linear(d, hd))
        self.v = init_linear(nn.Linear(d, hd))
        self.out = init_linear(nn.Linear(hd, d))
        self.ff1 = init_linear(nn.Linear(d, feedforward))
        self.ff2 = init_linear(nn.Linear(feedforward, d))
        self.norm1 = nn.LayerNorm(d)
        self.norm2 = nn.LayerNorm(d)

    def forward(self, seq, times):
        F_, W = seq.shape[0], seq.shape[1]
        H, D = self.H, self.D
        tokens = seq + self.time(sinusoidal(times.unsqueeze(-1), self.tf))
        first = tokens.select(1, 0)
        q = self.q(first).view(F_, H, 1, D)
        k = self.k(tokens).view(F_, W, H, D).transpose(1, 2)
        v = self.v(tokens).view(F_, W, H, D).transpose(1, 2)
        att = torch.softmax(torch.matmul(q, k.transpose(-1, -2)) / math.sqrt(D), -1)
        if self.p > 0 and self.training:
            att = Fn.dropout(att, self.p, True)
        mixed = torch.matmul(att, v).reshape(F_, H * D)
        x = self.norm1(first + self.out(mixed))
        return self.norm2(x + self.ff2(torch.relu(self.ff1(x))))


class BetaFC(nn.Module):
    def __init__(self, betas=16, freqs=2, hidden=64, out=32):
        super().__init__()
        self.betas, self.freqs = betas, freqs
        self.mlp = Mlp([betas * (1 + 2 * freqs), hidden, out], 1.0, True)

    def forward(self, b):
        return self.mlp(sinusoidal(fit_last(b, self.betas), self.freqs))


class TrjModel(nn.Module):
    """trj's TrjModelImpl for method "trj" with the config's defaults (registration order kept)."""

    def __init__(self, pose_dim, posing_hidden=(512, 256, 128), residual_hidden=(512, 256)):
        super().__init__()
        jac_hidden, jac_out, face_out, n_wks = 64, 32, 32, 100
        beta_dims, beta_out, self.time_freqs = 16, 32, 6
        face_width = face_out + n_wks
        self.beta_dims = beta_dims
        self.jac_fc = Mlp([9, jac_hidden, jac_out], 1.0, True)
        self.face_mlp = Mlp([6, 128, 128, 128, face_out], 1.0, True)
        self.posing = Mlp([jac_out + face_width + pose_dim, *posing_hidden, 9], 0.1)
        self.posing_in = SplitInput(self.posing.layers[0], [jac_out, face_width, pose_dim])
        self.encoder_p = JacobianEncoder()
        self.encoder_r = JacobianEncoder()
        self.beta_fc = BetaFC(beta_dims, 2, 64, beta_out)
        tenc = 1 + 2 * self.time_freqs
        parts = [jac_out, jac_out, jac_out, beta_out, tenc]
        self.residual = Mlp([sum(parts), *residual_hidden, 9], 0.01)
        self.residual_in = SplitInput(self.residual.layers[0], parts)
        self.beta_faces = Mlp([face_width, 128, 128], 1.0, True)
        self.beta_head = Mlp([128, 128, 64, beta_dims])

    def face_features(self, mesh):
        return torch.cat([self.face_mlp(mesh.centroid_normal), mesh.face_wks], -1)

    def forward_window(self, mesh, poses, betas, dt, state, mode="plain"):
        W, J0 = poses.shape[0], mesh.J0
        if mode == "split":
            JP = self.posing_split(mesh, poses)
        else:
            JP = self.posing_plain(mesh, poses)
        # A^P, A^R (residual.cpp); the same calls, in the same order (dropout's RNG), in both modes.
        times = torch.arange(W, dtype=J0.dtype) * float(dt)
        seqP = JP.transpose(0, 1)
        prev = state.get("previous")
        seqR = prev if prev is not None else J0.unsqueeze(1).expand(mesh.nf, W, 9)
        timesR = torch.arange(seqR.shape[1], dtype=J0.dtype) * float(dt)
        EP = self.encoder_p(seqP, times)
        ER = self.encoder_r(seqR, timesR)
        if mode == "split":
            JR, carried = self.residual_split(J0, EP, ER, betas, times, dt, state["residual"])
        else:
            JR, carried = self.residual_plain(J0, EP, ER, betas, times, dt, state["residual"])
        state["residual"] = carried
        state["previous"] = JR.transpose(0, 1)
        J = JP + JR
        X = PoissonSolve.apply(J.view(W, mesh.nf, 3, 3), mesh)
        return X, J

    # --mode plain: the release's call pattern (every network on the concatenation of its inputs).
    def posing_plain(self, mesh, poses):
        """f_P on (W*F) rows of [JacFC(J0) | C | pose] (233 wide), JacFC on the W*F repeated J0."""
        W, nf, J0 = poses.shape[0], mesh.nf, mesh.J0
        J0_rep = J0.unsqueeze(0).repeat(W, 1, 1)                              # (W, F, 9)
        face = self.face_features(mesh)                                       # (F, 132)
        x = torch.cat([self.jac_fc(J0_rep), face.unsqueeze(0).expand(W, nf, face.shape[-1]),
                       poses.unsqueeze(1).expand(W, nf, poses.shape[-1])], -1)  # (W, F, 233)
        return J0_rep + self.posing(x)                                        # (W, F, 9)

    def residual_rate(self, J0, EP, ER, betas, t):
        """f_R(t) on F rows of [JacFC(J0) | JacFC(E^P) | JacFC(E^R) | BetaFC | sin/cos(t)] (141 wide)."""
        nf = J0.shape[0]
        b = self.beta_fc(betas)
        tenc = sinusoidal(t.view(1, 1), self.time_freqs)
        x = torch.cat([self.jac_fc(J0), self.jac_fc(EP), self.jac_fc(ER), b.unsqueeze(0).expand(nf, b.shape[-1]),
                       tenc.expand(nf, tenc.shape[-1])], -1)
        return self.residual(x)                                               # (F, 9)

    def residual_plain(self, J0, EP, ER, betas, times, dt, residual):
        """Euler as torchdiffeq's fixed grid t_0 .. t_W: one f_R call per step, W steps in sequence,
        J^R_{k+1} = J^R_k + dt f_R(t_k); frames 0 .. W-1 read J^R_0 .. J^R_{W-1}, J^R_W is carried."""
        cur, frames = residual, []
        for k in range(times.shape[0]):
            frames.append(cur)
            cur = cur + float(dt) * self.residual_rate(J0, EP, ER, betas, times[k])
        return torch.stack(frames), cur                                       # (W, F, 9), (F, 9)

    # --mode split: trj's algorithm (src/trj/nn/posing.cpp, residual.cpp) in plain PyTorch.
    def posing_split(self, mesh, poses):
        J0 = mesh.J0
        jac, face = self.jac_fc(J0), self.face_features(mesh)
        pin = self.posing_in
        face_term = pin.part(0, jac) + pin.part(1, face) + pin.bias()          # (F, 512)
        per_frame = pin.part(2, poses)                                          # (W, 512)
        return J0 + self.posing.from_first(face_term.unsqueeze(0) + per_frame.unsqueeze(1))  # (W, F, 9)

    def residual_split(self, J0, EP, ER, betas, times, dt, residual):
        rin = self.residual_in
        window_term = (rin.part(0, self.jac_fc(J0)) + rin.part(1, self.jac_fc(EP)) + rin.part(2, self.jac_fc(ER))
                       + rin.part(3, self.beta_fc(betas)) + rin.bias())         # (F, 512)
        frame_term = rin.part(4, sinusoidal(times.unsqueeze(-1), self.time_freqs))  # (W, 512)
        rate = self.residual.from_first(window_term.unsqueeze(0) + frame_term.unsqueeze(1))  # (W, F, 9)
        JR = residual.unsqueeze(0) + float(dt) * (torch.cumsum(rate, 0) - rate)
        return JR, residual + float(dt) * rate.sum(0)

    def predict_betas(self, mesh):
        feats = self.face_features(mesh).detach()
        per_face = self.beta_faces(feats)
        w = mesh.face_areas / mesh.face_areas.sum()
        return self.beta_head((per_face * w.unsqueeze(1)).sum(0))


def start_sequence(mesh):
    return {"residual": torch.zeros(mesh.nf, 9, dtype=mesh.J0.dtype), "previous": None}


def window_losses(model, mesh, X, J, Xgt, Jgt, betas, alpha, beta_weight):
    """(total, vertex, jacobian, beta) of one window, as trj's windowLoss."""
    vertex = (X - Xgt).pow(2).sum(-1).mean()
    jacobian = (J - Jgt).pow(2).sum(-1).mean()
    lbeta = (model.predict_betas(mesh) - fit_last(betas, model.beta_dims)).pow(2).mean()
    return vertex + alpha * jacobian + beta_weight * lbeta, vertex, jacobian, lbeta


# ----------------------------------------------------------------------------- --check-modes

# float32 (the timed precision): the two modes sum in different orders, so they agree to rounding;
# float64: the same comparison on a double copy, where rounding is ~1e-16 and any difference in
# the math would show. Observed on the 508-face body (see the report): float32 loss 0 - 1e-7,
# gradients 8e-8 globally, 3e-5 for the worst tensor; float64 ~1e-14.
CHECK_RTOL = {"float32": {"loss": 1e-5, "grad_global": 1e-5, "grad_tensor": 1e-3, "carried": 1e-5},
              "float64": {"loss": 1e-10, "grad_global": 1e-10, "grad_tensor": 1e-8, "carried": 1e-10}}
# Gradients that are zero analytically (softmax is invariant to a shift of every key, so the key
# projection's bias gets none): compared to the global gradient scale, not to their own noise.
ZERO_GRAD = ("encoder_p.k.bias", "encoder_r.k.bias")


def check_modes(a, model, mesh, data, consts):
    """Plain and split on the same weights, data and dropout masks: one forward and backward each
    at the sequence's start, then again from split's carried state (non-zero J^R_0, A^R over J^R);
    in float32 and on a float64 copy of the model and the data."""
    import copy
    rng0 = torch.get_rng_state()
    t0 = time.perf_counter()

    def run(model, mesh, data, mode, state):
        poses, betas, Xgt, Jgt = data
        torch.set_rng_state(rng0)  # the same dropout masks (A^P then A^R) in both modes
        model.zero_grad(set_to_none=True)
        X, J = model.forward_window(mesh, poses, betas, consts[0], state, mode)
        losses = window_losses(model, mesh, X, J, Xgt, Jgt, betas, *consts[1:])
        losses[0].backward()
        grads = {n: None if p.grad is None else p.grad.detach().clone() for n, p in model.named_parameters()}
        carried = {k: state[k].detach().clone() for k in ("residual", "previous")}
        return [float(v.item()) for v in losses], grads, carried

    def rel(x, y):  # max |x - y| / max |y|
        return float((x - y).abs().max() / y.abs().max().clamp_min(1e-300))

    def compare(split, plain, tol):
        (ls, gs, cs), (lp, gp, cp) = split, plain
        missing = [n for n in gs if (gs[n] is None) != (gp[n] is None)]
        names = [n for n in gs if gs[n] is not None and gp[n] is not None]
        flat_s = torch.cat([gs[n].reshape(-1) for n in names])
        flat_p = torch.cat([gp[n].reshape(-1) for n in names])
        scale = float(flat_s.abs().max())
        per = {n: rel(gp[n], gs[n]) for n in names if n not in ZERO_GRAD}
        worst = max(per, key=per.get)
        zero = {n: max(float(gs[n].abs().max()), float(gp[n].abs().max())) / scale for n in ZERO_GRAD if n in names}
        out = {
            "loss_split": ls[0], "loss_plain": lp[0],
            "loss_rel_diff": abs(lp[0] - ls[0]) / max(abs(ls[0]), 1e-300),
            "loss_parts_rel_diff": {k: abs(p - q) / max(abs(q), 1e-300)
                                    for k, p, q in zip(("vertex", "jacobian", "beta"), lp[1:], ls[1:])},
            "grad_global_rel_diff": rel(flat_p, flat_s),
            "grad_max_tensor_rel_diff": per[worst], "grad_worst_tensor": worst,
            "grad_max_tensor_rel_diff_residual_net": max(v for n, v in per.items() if n.startswith("residual.")),
            "grad_max_tensor_rel_diff_posing_net": max(v for n, v in per.items() if n.startswith("posing.")),
            "zero_grad_tensors_max_over_global_scale": zero,
            "carried_residual_rel_diff": rel(cp["residual"], cs["residual"]),
            "carried_previous_rel_diff": rel(cp["previous"], cs["previous"]),
            "gradient_presence_mismatch": missing,
        }
        finite = bool(torch.isfinite(flat_s).all() and torch.isfinite(flat_p).all()) and all(
            math.isfinite(v) for v in ls + lp)
        ok = (finite and not missing and out["loss_rel_diff"] <= tol["loss"]
              and out["grad_global_rel_diff"] <= tol["grad_global"]
              and out["grad_max_tensor_rel_diff"] <= tol["grad_tensor"]
              and all(v <= tol["grad_global"] for v in zero.values())
              and max(out["carried_residual_rel_diff"], out["carried_previous_rel_diff"]) <= tol["carried"])
        return out, ok

    results, passed = {}, True
    for name, dtype in (("float32", torch.float32), ("float64", torch.float64)):
        m, msh = model, mesh
        if dtype != torch.float32:
            m = copy.deepcopy(model).to(dtype)
            msh = copy.copy(mesh)
            for attr in ("J0", "centroid_normal", "face_wks", "face_areas"):
                setattr(msh, attr, getattr(mesh, attr).to(dtype))
        d = tuple(x.to(dtype) for x in data)
        split = run(m, msh, d, "split", start_sequence(msh))
        plain = run(m, msh, d, "plain", start_sequence(msh))
        first, ok1 = compare(split, plain, CHECK_RTOL[name])
        cs = split[2]
        carried = lambda: {k: v.clone() for k, v in cs.items()}  # noqa: E731
        second, ok2 = compare(run(m, msh, d, "split", carried()), run(m, msh, d, "plain", carried()), CHECK_RTOL[name])
        results[name] = {"first_window": first, "carried_window": second, "passed": ok1 and ok2}
        passed = passed and ok1 and ok2
    model.zero_grad(set_to_none=True)
    print(json.dumps({
        "check": "modes", "mesh": a.mesh, "faces": int(mesh.nf), "vertices": int(mesh.nv), "frames": a.frames,
        "pose_dim": a.pose_dim, "threads": a.threads, "seed": a.seed, "tolerance": CHECK_RTOL,
        **results, "passed": passed, "seconds": time.perf_counter() - t0, "torch": torch.__version__,
    }))
    return 0 if passed else 1


# ----------------------------------------------------------------------------- main


def main():
    a = ARGS
    torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    rng = np.random.default_rng(a.seed)
    t_setup = time.perf_counter()
    V, F = read_obj(a.mesh)
    try:
        mesh = Mesh(V, F, a.mesh)
    except (RuntimeError, ValueError, np.linalg.LinAlgError, spla.ArpackError) as e:
        fail(f"{a.mesh}: {e}")
    W = a.frames
    # Poisson identity check (outside the timing): J = G X0 gives back X0, centred.
    Xc = mesh.rest_centred
    Jrest = mesh.jacobians(Xc[None]).reshape(1, mesh.nf, 3, 3)
    solve_err = float(np.abs(mesh.solve(Jrest)[0] - Xc).max() / max(np.abs(Xc).max(), 1e-30))

    # Targets: a smooth random deformation of the rest mesh, different per frame.
    diag = float(np.linalg.norm(V.max(0) - V.min(0)))
    freq = rng.normal(size=(3, 3)) * (2.0 / max(diag, 1e-12))
    phase = rng.uniform(0, 2 * np.pi, size=3)
    tt = np.arange(W)[:, None, None] / W
    disp = 0.02 * diag * np.sin(2 * np.pi * tt + (Xc @ freq)[None] + phase)  # (W, V, 3)
    Xgt = Xc[None] + disp
    for t in range(W):
        mesh.centre_cols(Xgt[t])
    Jgt = torch.from_numpy(mesh.jacobians(Xgt)).float()
    Xgt = torch.from_numpy(Xgt).float()
    poses = 0.3 * torch.randn(W, a.pose_dim)
    betas = torch.randn(16)
    dt, alpha, beta_weight = 1.0 / 30.0, 0.05, 1.0

    model = TrjModel(a.pose_dim)
    model.train()
    params = list(model.parameters())
    n_params = sum(p.numel() for p in params)
    opt = torch.optim.Adam(params, lr=1e-3, betas=(0.9, 0.999), eps=1e-8, weight_decay=0, foreach=False)
    setup_seconds = time.perf_counter() - t_setup

    if a.check_modes:
        return check_modes(a, model, mesh, (poses, betas, Xgt, Jgt), (dt, alpha, beta_weight))

    state = start_sequence(mesh)
    steps, losses, parts = [], [], []
    for i in range(a.warmup + a.steps):
        if a.restart_sequence:
            state = start_sequence(mesh)
        t0 = time.perf_counter()
        opt.zero_grad()  # trj's zero_grad in 1.13: grads zeroed in place, kept
        t1 = time.perf_counter()
        X, J = model.forward_window(mesh, poses, betas, dt, state, a.mode)
        total, vertex, jacobian, lbeta = window_losses(model, mesh, X, J, Xgt, Jgt, betas, alpha, beta_weight)
        value = total.item()
        vertex.item()
        if not math.isfinite(value):
            fail(f"non-finite loss at step {i + 1}", 3)
        t2 = time.perf_counter()
        total.backward()
        t3 = time.perf_counter()
        if not all(bool(torch.isfinite(p.grad).all()) for p in params if p.grad is not None):
            fail(f"non-finite gradient at step {i + 1}", 3)
        opt.step()
        if not all(bool(torch.isfinite(p).all()) for p in params):
            fail(f"non-finite parameters after step {i + 1}", 3)
        state["residual"] = state["residual"].detach()
        state["previous"] = state["previous"].detach()
        t4 = time.perf_counter()
        losses.append(value)
        parts.append({"vertex": vertex.item(), "jacobian": jacobian.item(), "beta": lbeta.item()})
        if i >= a.warmup:
            steps.append((t4 - t0, t2 - t1, t3 - t2, (t4 - t3) + (t1 - t0)))

    tot = [s[0] for s in steps]
    mean = lambda k: float(sum(s[k] for s in steps) / len(steps))  # noqa: E731
    tun = os.environ.get("GLIBC_TUNABLES", "")
    out = {
        "peer": "trj-train-step-pytorch",
        "mode": a.mode,
        "mesh": a.mesh,
        "faces": int(mesh.nf),
        "vertices": int(mesh.nv),
        "components": int(mesh.ncomp),
        "frames": W,
        "pose_dim": a.pose_dim,
        "threads": a.threads,
        "hugetlb": "glibc.malloc.hugetlb=1" in tun,
        "glibc_tunables": tun,
        "steps": a.steps,
        "warmup": a.warmup,
        "seconds_per_step": {"mean": float(sum(tot) / len(tot)), "min": float(min(tot))},
        "seconds_per_stage": {"forward": mean(1), "backward": mean(2), "optimizer": mean(3)},
        "parameters": int(n_params),
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "setup_seconds": setup_seconds,
        "poisson_identity_rel_error": solve_err,
        "losses": losses,
        "loss_parts": {"first": parts[0], "last": parts[-1]},
        "torch": torch.__version__,
    }
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
