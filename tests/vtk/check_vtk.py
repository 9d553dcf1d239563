"""Read kneader's VTK output back with the real VTK library and compare it with kneader's CSV.

Usage: check_vtk.py PVD STATE_DIR [--every K] [--grid 1] [--series SERIES_CSV]

- PVD: the collection; every file it lists is read with vtkXMLPolyDataReader.
- STATE_DIR: state.csv (or final.csv), box.csv (optional), contacts.csv of the LAST frame
  (`-`: only read every file and check the collection).
- --every K: every step but the last is a multiple of K.
- --grid 1: the times are step x h (kneading's time grid).
- --series: a `kneader run` series.csv; the collection's times must equal its `t` at the
  listed steps exactly.

Prints one line per check and exits 1 on the first failure.
"""
import csv
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import vtk

DISC_FIELDS = {"id", "radius", "velocity", "angular_velocity", "angle", "coordination"}
DISC_BOX_FIELDS = {"stress_contribution_raw"}
CONTACT_CELL_RAW = {"normal_force_raw", "tangential_force_raw", "rolling_torque_raw", "state",
                    "gap", "normal", "disc_i", "partner"}
CONTACT_CELL_FC = {"normal_force", "tangential_force", "rolling_torque"}
STATES = {"open": 0, "stick": 1, "slide": 2, "roll": 3, "cohesive-tension": 4}


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def read(path):
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(str(path))
    r.Update()
    if r.GetErrorCode() != 0:
        fail(f"{path}: VTK reader error {r.GetErrorCode()}")
    o = r.GetOutput()
    return o


def names(data):
    return {data.GetArrayName(i) for i in range(data.GetNumberOfArrays())}


def rows(path):
    if path.name == "contacts.csv" and not path.is_file():
        return []  # a state saved before any step: no contacts
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main():
    args = sys.argv[1:]
    pvd, state = Path(args[0]), Path(args[1])
    opts = dict(zip(args[2::2], args[3::2]))
    root = ET.parse(pvd).getroot()
    sets = root.find("Collection").findall("DataSet")
    if not sets or len(sets) % 3:
        fail(f"{pvd}: {len(sets)} data sets, expected a positive multiple of 3")
    frames = []
    for k in range(0, len(sets), 3):
        trio = sets[k:k + 3]
        t = {float(d.get("timestep")) for d in trio}
        steps = {int(d.get("step")) for d in trio}
        parts = [d.get("part") for d in trio]
        if len(t) != 1 or len(steps) != 1 or parts != ["0", "1", "2"]:
            fail(f"frame {k // 3}: parts {parts}, times {t}, steps {steps}")
        files = [pvd.parent / d.get("file") for d in trio]
        for f in files:
            if not f.is_file():
                fail(f"{f} listed in the collection is missing")
        frames.append((t.pop(), steps.pop(), files))
    times = [f[0] for f in frames]
    steps = [f[1] for f in frames]
    if any(b <= a for a, b in zip(times, times[1:])) or any(b <= a for a, b in zip(steps, steps[1:])):
        fail("times / steps do not increase")
    print(f"ok: {len(frames)} frames, steps {steps[0]}..{steps[-1]}, t {times[0]}..{times[-1]}")
    if str(state) == "-":
        state = None
    if "--every" in opts:
        k = int(opts["--every"])
        bad = [s for s in steps[:-1] if s % k]
        if bad:
            fail(f"steps not multiples of {k}: {bad[:5]}")
        print(f"ok: steps are multiples of {k} (and the last step {steps[-1]})")
    if "--grid" in opts:
        # kneading: t = n h on the run's grid (computed as n * h); h from the last frame
        h = times[-1] / steps[-1]
        worst = max(abs(t - n * h) / abs(t) for t, n in zip(times, steps) if n)
        if worst > 1e-15:
            fail(f"pvd times differ from step * h by {worst:e} (relative)")
        print(f"ok: pvd times = step x h, h = {h!r} (worst relative difference {worst:e})")
    if "--series" in opts:
        by_step = {int(r["step"]): float(r["t"]) for r in rows(Path(opts["--series"]))}
        for t, n, _ in frames:
            if by_step.get(n) != t:
                fail(f"step {n}: pvd time {t!r} vs series.csv {by_step.get(n)!r}")
        print("ok: pvd times equal series.csv t at every written step, to the bit")
    # Every file parses.
    for _, _, files in frames:
        for f in files:
            read(f)
    print(f"ok: all {3 * len(frames)} files read by VTK {vtk.vtkVersion.GetVTKVersion()}")

    if state is None:
        print("PASS")
        return
    # The last frame against the CSV files.
    _, _, (fd, fc, fw) = frames[-1]
    sfile = state / "state.csv" if (state / "state.csv").is_file() else state / "final.csv"
    srows = rows(sfile)
    d = read(fd)
    n = len(srows)
    if d.GetNumberOfPoints() != n or d.GetNumberOfCells() != n or d.GetNumberOfVerts() != n:
        fail(f"discs: {d.GetNumberOfPoints()} points / {d.GetNumberOfCells()} cells for {n} discs")
    pd = d.GetPointData()
    has_box = (state / "box.csv").is_file()
    want = DISC_FIELDS | (DISC_BOX_FIELDS if has_box else set())
    got = names(pd)
    crows = rows(state / "contacts.csv")
    fcv = float(crows[0]["fc"]) if crows else 0.0
    if has_box and fcv > 0:
        want |= {"stress_contribution"}
    if got != want:
        fail(f"disc fields {sorted(got)} != {sorted(want)}")
    rad, vel, om = pd.GetArray("radius"), pd.GetArray("velocity"), pd.GetArray("angular_velocity")
    for i, r in enumerate(srows):
        p = d.GetPoint(i)
        exp = (float(r["x"]), float(r["y"]), float(r["r"]))
        if (p[0], p[1], rad.GetValue(i)) != exp or p[2] != 0.0:
            fail(f"disc {i}: VTK {(p[0], p[1], rad.GetValue(i))!r} vs CSV {exp!r}")
        v = vel.GetTuple3(i)
        if (v[0], v[1], om.GetValue(i)) != (float(r["vx"]), float(r["vy"]), float(r["omega"])):
            fail(f"disc {i}: velocity {v!r}, omega {om.GetValue(i)!r} differ from CSV")
        if pd.GetArray("id").GetValue(i) != int(r["id"]):
            fail(f"disc {i}: id")
    print(f"ok: discs: {n} points and vertex cells, fields {sorted(got)}; "
          "x, y, radius, velocity, angular velocity equal the CSV to the bit")
    coord = [0] * n
    for r in crows:
        if r["j"] and r["holds"] == "1":
            coord[int(r["i"])] += 1
            coord[int(r["j"])] += 1
    if [pd.GetArray("coordination").GetValue(i) for i in range(n)] != coord:
        fail("coordination differs from contacts.csv")

    c = read(fc)
    m = len(crows)
    if c.GetNumberOfCells() != m or c.GetNumberOfLines() != m or c.GetNumberOfPoints() != 2 * m:
        fail(f"contacts: {c.GetNumberOfPoints()} points / {c.GetNumberOfCells()} cells for {m} rows")
    cd = c.GetCellData()
    want = CONTACT_CELL_RAW | (CONTACT_CELL_FC if fcv > 0 else set())
    if names(cd) != want:
        fail(f"contact cell fields {sorted(names(cd))} != {sorted(want)}")
    want_p = {"normal_force_raw", "abs_normal_force_raw"}
    if fcv > 0:
        want_p |= {"normal_force", "abs_normal_force"}
    if names(c.GetPointData()) != want_p:
        fail(f"contact point fields {sorted(names(c.GetPointData()))}")
    fnr, st, gap = cd.GetArray("normal_force_raw"), cd.GetArray("state"), cd.GetArray("gap")
    fnf = cd.GetArray("normal_force")
    for k, r in enumerate(crows):
        if fnr.GetValue(k) != float(r["fn_raw"]):
            fail(f"contact {k}: normal_force_raw {fnr.GetValue(k)!r} vs CSV {r['fn_raw']}")
        if fcv > 0 and fnf.GetValue(k) != float(r["fn"]):
            fail(f"contact {k}: normal_force {fnf.GetValue(k)!r} vs CSV {r['fn']}")
        if st.GetValue(k) != STATES[r["state"]] or gap.GetValue(k) != float(r["gap"]):
            fail(f"contact {k}: state / gap differ")
        a = c.GetPoint(2 * k)
        i = int(r["i"])
        if (a[0], a[1]) != (float(srows[i]["x"]), float(srows[i]["y"])):
            fail(f"contact {k}: line does not start at disc {i}")
        if r["j"]:
            j = int(r["j"])
            b = c.GetPoint(2 * k + 1)
            if (b[0], b[1]) != (float(srows[j]["x"]), float(srows[j]["y"])):
                fail(f"contact {k}: line does not end at disc {j}")
        cell = c.GetCell(k)
        if cell.GetNumberOfPoints() != 2 or (cell.GetPointId(0), cell.GetPointId(1)) != (2 * k, 2 * k + 1):
            fail(f"contact {k}: cell is not the segment ({2 * k}, {2 * k + 1})")
    print(f"ok: contacts: {m} line cells, {2 * m} points, fields {sorted(want)}; "
          "normal force (raw and in F_c), state, gap equal contacts.csv to the bit")
    w = read(fw)
    if has_box:
        b = rows(state / "box.csv")[0]
        bounds = w.GetBounds()
        exp = (float(b["xmin"]), float(b["xmax"]), float(b["ymin"]), float(b["ymax"]))
        if w.GetNumberOfPoints() != 4 or w.GetNumberOfLines() != 1 or bounds[:4] != exp:
            fail(f"walls: {w.GetNumberOfPoints()} points, bounds {bounds} vs box {exp}")
        print("ok: walls: one closed polyline on the box")
    print("PASS")


main()
