#!/usr/bin/env python3
"""ctest Python.TraceHdf5EqualsCsv: `revreplay trace --format hdf5` writes, in trace.h5, the same
numbers as the CSVs of `--format csv`, to the last bit (CVODE and --integrator euler, with
snapshots, and with every replay disrupted); every event name is described by the codes
attribute, which lists replay_disrupted only where it can occur; the manifest attribute is manifest.json's text; `--format xml` is refused (exit 2)
before anything is written; the default format is csv, unchanged.

usage: trace_hdf5_test.py REVREPLAY_BINARY SOURCE_DIR
"""
import csv
import filecmp
import json
import os
import subprocess
import sys
import tempfile

import h5py
import numpy as np

# dataset -> (CSV file, column prefix of its header; None: a 72 x 100 matrix without header)
SERIES = {
    "rates": ("rates.csv", "rate"),
    "currents": ("currents.csv", "I"),
    "psi": ("psi.csv", "psi"),
    "stp_d": ("stp_d.csv", "D"),
    "stp_f": ("stp_f.csv", "F"),
    "place_input": ("place_input.csv", "I_place"),
    "action_mean": ("action_mean.csv", "ytilde"),
    "action": ("action.csv", "y"),
}
SNAPSHOTS = ["20", "30.5"]  # --snapshot-at tokens
MATRICES = ["weights_final", "elig_final"] + [f"{m}_t{tok}" for tok in SNAPSHOTS for m in ("weights", "elig")]

failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what, file=sys.stderr)


def read_csv(path, header=True):
    """Every value parsed by Python's float (correctly rounded, so the shortest round-trip text
    gives back the very double that was written)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head = rows.pop(0) if header else None
    return head, np.array([[float(x) for x in r] for r in rows], dtype=np.float64)


def bit_equal(a, b):
    """Same shape, same float64 bits (np.array_equal alone would take -0.0 for 0.0)."""
    a, b = np.asarray(a), np.asarray(b)
    return (a.dtype == np.float64 and b.dtype == np.float64 and a.shape == b.shape and np.array_equal(a, b)
            and np.array_equal(a.view(np.uint64), b.view(np.uint64)))


def run(binary, args, cwd):
    return subprocess.run([binary, "trace"] + args, cwd=cwd, capture_output=True, text=True)


def compare(binary, traj, work, label, extra):
    csv_dir, h5_dir = os.path.join(work, label + "_csv"), os.path.join(work, label + "_h5")
    common = ["--trajectory", traj, "--snapshot-at", ",".join(SNAPSHOTS)] + extra
    for out, fmt in ((csv_dir, []), (h5_dir, ["--format", "hdf5"])):
        r = run(binary, common + ["--out", out] + fmt, work)
        if r.returncode != 0:
            sys.exit(f"{label}: revreplay trace {' '.join(fmt)} failed ({r.returncode}): {r.stderr}")
    # (.revreplay-output.json: the marker every revreplay output carries, docs/cli.md)
    check(sorted(os.listdir(h5_dir)) == [".revreplay-output.json", "manifest.json", "trace.h5"],
          f"{label}: hdf5 writes {os.listdir(h5_dir)}")

    with h5py.File(os.path.join(h5_dir, "trace.h5"), "r") as f:
        names = set()
        f.visititems(lambda n, o: names.add(n) if isinstance(o, h5py.Dataset) else None)
        want = {"t", "events/t", "events/name"} | set(SERIES) | set(MATRICES)
        check(names == want, f"{label}: datasets {sorted(names)}, expected {sorted(want)}")

        t = None
        for ds, (fname, prefix) in SERIES.items():
            head, data = read_csv(os.path.join(csv_dir, fname))
            n = data.shape[1] - 1
            check(head == ["t"] + [f"{prefix}_{i}" for i in range(n)], f"{label}: {fname} header")
            check(n == (72 if ds.startswith("action") else 100), f"{label}: {fname} has {n} value columns")
            check(bit_equal(f[ds][...], data[:, 1:]), f"{label}: /{ds} differs from {fname}")
            if t is None:
                t = data[:, 0]
                check(bit_equal(f["t"][...], t), f"{label}: /t differs from the t column of {fname}")
            else:
                check(bit_equal(data[:, 0], t), f"{label}: the t column of {fname} differs from rates.csv's")
            check(f[ds].compression == "gzip" and f[ds].shuffle, f"{label}: /{ds} is not shuffled + deflated")
        check(f["t"].shape == (len(t),) and len(t) > 1000, f"{label}: /t has shape {f['t'].shape}")

        for ds in MATRICES:
            _, data = read_csv(os.path.join(csv_dir, ds + ".csv"), header=False)
            check(data.shape == (72, 100), f"{label}: {ds}.csv is {data.shape}")
            check(bit_equal(f[ds][...], data), f"{label}: /{ds} differs from {ds}.csv")

        with open(os.path.join(csv_dir, "events.csv"), newline="") as ef:
            rows = list(csv.reader(ef))
        check(rows[0] == ["t", "event"], f"{label}: events.csv header {rows[0]}")
        ev_t = np.array([float(r[0]) for r in rows[1:]], dtype=np.float64)
        ev_name = [r[1] for r in rows[1:]]
        check(len(ev_name) >= 4, f"{label}: only {len(ev_name)} events")
        check(bit_equal(f["events/t"][...], ev_t), f"{label}: /events/t differs from events.csv")
        check(list(f["events/name"].asstr()[...]) == ev_name, f"{label}: /events/name differs from events.csv")
        codes = {c.split(":")[0] for c in f["events/name"].attrs["codes"]}
        check(set(ev_name) <= codes, f"{label}: events without a code attribute entry: {set(ev_name) - codes}")
        check(("replay_disrupted" in codes) == ("replay.disruption=1" in extra),
              f"{label}: replay_disrupted listed in the codes {sorted(codes)} (only where it can occur)")
        if "replay.disruption=1" in extra:
            check("replay_disrupted" in ev_name and "replay_injection_start" not in ev_name,
                  f"{label}: a fully disrupted trace's events {sorted(set(ev_name))}")

        text = f.attrs["manifest"]
        check(isinstance(text, str), f"{label}: the manifest attribute is {type(text)}, not a string")
        with open(os.path.join(h5_dir, "manifest.json")) as mf:
            check(mf.read() == text, f"{label}: the manifest attribute is not manifest.json's text")
        m = json.loads(text)
        check(m["command"] == "trace", f"{label}: manifest command {m.get('command')}")
        check(m["files"] == ["trace.h5"], f"{label}: manifest files {m.get('files')}")
        check("--format" in m["argv"] and "hdf5" in m["argv"], f"{label}: manifest argv {m.get('argv')}")
        check(f.attrs["version"] == m["build"]["version"], f"{label}: version attribute {f.attrs['version']}")
        check(f.attrs["git_revision"] == m["build"]["git_revision"], f"{label}: git_revision attribute")
    with open(os.path.join(csv_dir, "manifest.json")) as mf:
        mc = json.load(mf)
    check(mc["run"]["samples"] == m["run"]["samples"] == len(t), f"{label}: samples differ")
    check(mc["run"]["integrator"] == m["run"]["integrator"], f"{label}: integrators differ")
    return csv_dir, m["run"]["integrator"]


def main():
    binary, source = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    traj = os.path.join(source, "validation", "trajectories", "winding_two_goals.csv")
    with tempfile.TemporaryDirectory(prefix="revreplay_h5_") as work:
        integrators = []
        for label, extra in (("cvode", []), ("euler", ["--integrator", "euler"]),
                             ("disrupted", ["--set", "replay.disruption=1"])):
            csv_dir, integrator = compare(binary, traj, work, label, extra)
            integrators.append(integrator)
            if label == "cvode":  # the default is csv, and --format csv writes the same files
                explicit = os.path.join(work, "explicit_csv")
                r = run(binary, ["--trajectory", traj, "--snapshot-at", ",".join(SNAPSHOTS), "--format", "csv",
                                 "--out", explicit], work)
                check(r.returncode == 0, f"--format csv failed: {r.stderr}")
                data = sorted(f for f in os.listdir(csv_dir) if f.endswith(".csv"))
                check(sorted(f for f in os.listdir(explicit) if f.endswith(".csv")) == data, "--format csv: other files")
                _, mismatch, errors = filecmp.cmpfiles(csv_dir, explicit, data, shallow=False)
                check(not mismatch and not errors, f"--format csv differs from the default in {mismatch + errors}")
        check(integrators[0] != integrators[1], f"both runs used {integrators[0]}")

        bad = os.path.join(work, "bad")
        r = run(binary, ["--trajectory", traj, "--out", bad, "--format", "xml"], work)
        check(r.returncode == 2, f"--format xml: exit code {r.returncode}")
        check("--format" in r.stderr and "xml" in r.stderr and "csv|hdf5" in r.stderr,
              f"--format xml: message {r.stderr!r}")
        check(not os.path.exists(bad), "--format xml: the output directory was created")
    if failures:
        sys.exit(f"{len(failures)} check(s) failed")
    print("trace --format hdf5 equals the CSVs to the bit (" + ", ".join(integrators) + ")")


if __name__ == "__main__":
    main()
