#!/usr/bin/env python3
"""The peer comparison of `[forces] assign = "max_stability"`: the same problem as a CVXPY SDP.

For an all-rolling grasp H is affine in the contact forces, H(f) = H0 + sum_k f_k H_k. This script
builds H0 and H_k from graspopt itself (`analyze --format json` with given forces: all forces zero,
then one unit force component at a time), states

    maximise t  subject to  D H(f) D - t I  PSD,
                            sum c_i + m g = 0,  sum (p_i - p_o) x c_i + (p_g - p_o) x m g = 0,
                            grip <= lambda_i <= limit,  |gamma_i| <= mu_i lambda_i,

with c_i = -lambda_i n_i + gamma_i t_i (SCENARIO.md, `[forces]`), solves it with CVXPY's SDP
solvers, and prints the optimum, the time per solve and graspopt's own answer for the same file.

Usage: scripts/cvxpy_max_stability.py SCENARIO.toml [--graspopt PATH] [--repeat N]
Needs: pip install cvxpy. The scenario must be one grid point (point 0 is used) whose contacts are
written with `point` and `normal` (numbers or expressions in pi), all rolling, `[select] scale`
optional (objective lambda_min). Not part of the test suite: a measurement, reported in the notes.
"""

import argparse
import copy
import json
import math
import subprocess
import sys
import tempfile
import time
import tomllib

import cvxpy as cp
import numpy as np


ENV = {k: getattr(math, k) for k in ("pi", "sin", "cos", "tan", "sqrt", "atan2", "asin", "acos")}


def num(v):
    """A scenario number: a float, or an expression string in pi and the usual functions."""
    if isinstance(v, (int, float)):
        return float(v)
    return float(eval(v, {"__builtins__": {}}, ENV))


def fix_point_zero(scen):
    """Grid point 0: every sweep variable at its first value, substituted where it is used."""
    sweep = scen.pop("sweep", {})
    names = {}
    for k, v in sweep.items():
        names[k] = v["values"][0] if "values" in v else num(v["from"])
    ENV.update({k: v for k, v in names.items() if not isinstance(v, str)})

    def walk(x):
        if isinstance(x, dict):
            return {k: walk(v) for k, v in x.items()}
        if isinstance(x, list):
            return [walk(v) for v in x]
        if isinstance(x, str) and x in names and isinstance(names[x], str):
            return names[x]
        if isinstance(x, str) and any(n in x for n in names):
            try:
                return num(x)
            except Exception:
                return x
        return x

    return walk(scen)


def dump_toml(d):
    """Enough of a TOML writer for scenario files (tables, arrays of tables, scalars, arrays)."""
    out = []

    def scalar(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(scalar(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {scalar(x)}" for k, x in v.items()) + " }"
        return repr(float(v)) if isinstance(v, float) else str(v)

    def table(prefix, t, header):
        if header:
            out.append(header)
        subs = []
        for k, v in t.items():
            if isinstance(v, dict) and k in ("object", "contact", "forces", "select", "sweep", "shape"):
                subs.append((k, v))
            elif isinstance(v, list) and v and isinstance(v[0], dict) and k == "finger":
                subs.append((k, v))
            else:
                out.append(f"{k} = {scalar(v)}")
        for k, v in subs:
            name = f"{prefix}.{k}" if prefix else k
            if isinstance(v, list):
                for item in v:
                    table(name, item, f"[[{name}]]")
            else:
                table(name, v, f"[{name}]")

    table("", d, None)
    return "\n".join(out) + "\n"


def analyze(graspopt, scen, required=True):
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
        f.write(dump_toml(scen))
        path = f.name
    r = subprocess.run([graspopt, "analyze", path, "--format", "json"], capture_output=True, text=True)
    if r.returncode != 0:
        if required:
            sys.exit(f"graspopt analyze failed: {r.stderr}")
        return {"error": r.stderr.strip()}
    return json.loads(r.stdout)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario")
    ap.add_argument("--graspopt", default="graspopt")
    ap.add_argument("--repeat", type=int, default=20)
    a = ap.parse_args()
    with open(a.scenario, "rb") as f:
        scen = fix_point_zero(tomllib.load(f))
    forces = scen.get("forces", {})
    grip, limit = num(forces["grip"]), num(forces["limit"])
    obj = scen.get("object", {})
    pose = [num(x) for x in obj.get("pose", [0, 0, 0])]
    m = num(obj.get("mass", 0))
    com = [num(x) for x in obj.get("com", [0, 0])]
    g = np.array([num(x) for x in obj.get("gravity", [0, -9.81])])
    scale = [num(x) for x in scen.get("select", {}).get("scale", [1, 1, 1])]
    D = np.diag(scale)
    R = np.array([[math.cos(pose[2]), -math.sin(pose[2])], [math.sin(pose[2]), math.cos(pose[2])]])
    po = np.array(pose[:2])
    pg = po + R @ np.array(com)

    fingers = scen["finger"]
    n = len(fingers)
    normals, tangents, points, mus = [], [], [], []
    for fi in fingers:
        c = fi["contact"]
        if c.get("mode") != "rolling":
            sys.exit("every contact must roll (H is affine in the forces only then)")
        th = num(c["normal"]) + pose[2]
        nn = np.array([math.cos(th), math.sin(th)])
        normals.append(nn)
        tangents.append(np.array([-nn[1], nn[0]]))
        points.append(po + R @ np.array([num(x) for x in c["point"]]))
        mus.append(num(c["friction"]))

    # H as an affine function of (lambda_1, gamma_1, ..., lambda_n, gamma_n), from graspopt itself.
    given = copy.deepcopy(scen)
    given["forces"] = {"assign": "given"}
    given.pop("select", None)

    def h_of(x):
        s = copy.deepcopy(given)
        for i, fi in enumerate(s["finger"]):
            lam, gam = x[2 * i], x[2 * i + 1]
            f = lam * normals[i] - gam * tangents[i]  # the finger's force f_i = -c_i
            fi["force"] = [float(f[0]), float(f[1])]
        return np.array(analyze(a.graspopt, s)["H"])

    H0 = h_of(np.zeros(2 * n))
    Hk = []
    for k in range(2 * n):
        e = np.zeros(2 * n)
        e[k] = 1.0
        Hk.append(h_of(e) - H0)

    lam = cp.Variable(n)
    gam = cp.Variable(n)
    t = cp.Variable()
    Hf = D @ H0 @ D
    for i in range(n):
        Hf = Hf + lam[i] * (D @ Hk[2 * i] @ D) + gam[i] * (D @ Hk[2 * i + 1] @ D)
    Hs = (Hf + Hf.T) / 2
    cons = [Hs - t * np.eye(3) >> 0, lam >= grip, lam <= limit]
    fx = m * g[0]
    fy = m * g[1]
    mz = (pg[0] - po[0]) * m * g[1] - (pg[1] - po[1]) * m * g[0]
    for i in range(n):
        cons.append(cp.abs(gam[i]) <= mus[i] * lam[i])
        r = points[i] - po
        cx = -lam[i] * normals[i][0] + gam[i] * tangents[i][0]
        cy = -lam[i] * normals[i][1] + gam[i] * tangents[i][1]
        fx = fx + cx
        fy = fy + cy
        mz = mz + r[0] * cy - r[1] * cx
    cons += [fx == 0, fy == 0, mz == 0]
    prob = cp.Problem(cp.Maximize(t), cons)

    results = {}
    for solver in ("CLARABEL", "SCS"):
        if solver not in cp.installed_solvers():
            continue
        times, solve_times = [], []
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            prob.solve(solver=solver)
            times.append(time.perf_counter() - t0)
            solve_times.append(prob.solver_stats.solve_time or float("nan"))
        results[solver] = (prob.value, float(np.median(times)), float(np.median(solve_times)))

    ours = copy.deepcopy(scen)
    ours["forces"] = dict(forces, assign="max_stability")
    d = analyze(a.graspopt, ours, required=False)
    print(f"scenario: {a.scenario}  ({n} rolling contacts)")
    print(f"graspopt max_stability: force_objective = {d.get('force_objective')!r}, force_gap = {d.get('force_gap')!r}")
    for solver, (v, tt, st) in results.items():
        print(f"CVXPY + {solver}: optimum = {v!r}; per solve (median of {a.repeat}): "
              f"{tt * 1e3:.3f} ms total (CVXPY canonicalisation + solver), solver alone {st * 1e3:.3f} ms")


if __name__ == "__main__":
    main()
