#!/usr/bin/env python3
"""Write the C3D test fixtures in tests/fixtures/c3d/ from a synthetic trial's CSV.

Usage (from the crate root):

    cargo run -- synth --seed 7 --platforms two --grf-noise-n 0 -o tests/fixtures/c3d/synth_two.csv
    pip install ezc3d==1.7.2 numpy
    python3 scripts/make_c3d_fixtures.py tests/fixtures/c3d/synth_two.csv tests/fixtures/c3d

It writes, with the independent `ezc3d` writer (PyPI), the same trial as C3D twice:

- synth_two.c3d: lab x = direction of travel, z up (the import's default `axes=x,z`);
- synth_two_rotated.c3d: lab y = craniocaudal with the horse walking towards -y, x lateral,
  z up (needs `axes=y,z`; the travel direction is detected as `-`), the plates turned too.

Both: float format, points at the CSV's rate, analog at twice that rate (both samples of a
frame hold the frame's value, so averaging gives it back), one TYPE-2 force plate per hoof
contact in the CSV (centred under the contact's centre of pressure, 600 x 400 mm, origin
40 mm below the surface), whose channels hold the CSV's GRF (the force on the horse, as in
every real C3D sample checked: plate z down, Fz negative in stance) in plate axes, in N and
N.mm about the plate origin, and the four back sensors as analog channels
`back_s1_n`..`back_s4_n`. Marker labels carry a `Horse:` subject prefix and mixed case; the
coffin markers are labelled `LF_Hoof` and `LH_Hoof` (needing a marker map), and a static
`Horse:Ref` marker is added (ignored by the import).

It also writes expected_plates.json: ezc3d's own force and centre of pressure for each
plate of synth_two.c3d (read back with extract_forceplat_data=True), an independent
computation the Rust tests compare with theirs.
"""

import csv
import json
import sys

import ezc3d
import numpy as np

PLATE_HALF_X_MM = 300.0  # along travel
PLATE_HALF_Y_MM = 200.0
ORIGIN_DEPTH_MM = 40.0
LABELS = {"fore_coffin": "LF_Hoof", "hind_coffin": "LH_Hoof"}


def read_csv(path):
    with open(path) as f:
        rows = [r for r in csv.reader(line for line in f if not line.startswith("#"))]
    header, data = rows[0], np.array(rows[1:], dtype=float)
    return {name: data[:, i] for i, name in enumerate(header)}


def contacts(fz):
    runs, start = [], None
    for i, v in enumerate(fz):
        if v > 0 and start is None:
            start = i
        if v <= 0 and start is not None:
            runs.append((start, i))
            start = None
    if start is not None:
        runs.append((start, len(fz)))
    return runs


def write(cols, out_path, rotated):
    n = len(cols["time_s"])
    rate = round(1.0 / np.median(np.diff(cols["time_s"])))
    markers = sorted({k[: -len("_y_mm")] for k in cols if k.endswith("_y_mm") and "_cop_" not in k})

    # Lab position (mm) of a sagittal point (y craniocaudal, z up) at lateral offset `lat`.
    def lab(y, z, lat):
        if rotated:
            return np.array([lat + 0 * y, -y, z])
        return np.array([y, lat + 0 * y, z])

    # Lab direction of a sagittal force.
    def lab_vec(fy, fz):
        if rotated:
            return np.array([0 * fy, -fy, fz])
        return np.array([fy, 0 * fy, fz])

    labels, points = [], []
    for m in markers:
        label = LABELS.get(m, "Horse:" + m.upper() if m.startswith("fore") else "Horse:" + m.title())
        labels.append(label)
        points.append(lab(cols[m + "_y_mm"], cols[m + "_z_mm"], 0.0))
    labels.append("Horse:Ref")
    points.append(lab(np.full(n, 500.0), np.full(n, 1000.0), 800.0))
    pts = np.ones((4, len(labels), n))
    for k, p in enumerate(points):
        pts[:3, k, :] = p
    pts[3, :, :] = 0.0  # residual 0: valid

    plates = []  # (hoof, a, b, centre_lab)
    for hoof in ["fore", "hind"]:
        for a, b in contacts(cols[hoof + "_grf_z_n"]):
            cy = float(np.mean(cols[hoof + "_cop_y_mm"][a:b]))
            plates.append((hoof, a, b, lab(np.array([cy]), np.array([0.0]), 0.0)[:, 0]))

    # Plate axes in the lab: plate x along travel, plate y to the left... z down.
    if rotated:
        px, py, pz = np.array([0, -1.0, 0]), np.array([-1.0, 0, 0]), np.array([0, 0, -1.0])
    else:
        px, py, pz = np.array([1.0, 0, 0]), np.array([0, -1.0, 0]), np.array([0, 0, -1.0])
    rot = np.column_stack([px, py, pz])  # plate -> lab
    origin = np.array([0.0, 0.0, -ORIGIN_DEPTH_MM])  # plate origin -> surface centre, plate frame

    spf = 2
    analog_labels, analog = [], []
    corners, origins, channels = [], [], []
    for k, (hoof, a, b, centre) in enumerate(plates):
        grf = lab_vec(cols[hoof + "_grf_y_n"], cols[hoof + "_grf_z_n"])
        grf[:, :a] = 0.0
        grf[:, b:] = 0.0
        cop = lab(cols[hoof + "_cop_y_mm"], np.zeros(n), 0.0)
        f_local = rot.T @ grf
        # Application point relative to the plate origin, plate frame: R^T (cop - centre) + origin.
        p_local = rot.T @ (cop - centre[:, None]) + origin[:, None]
        m_local = np.cross(p_local.T, f_local.T).T
        signals = np.vstack([f_local, m_local])
        for j, name in enumerate(["Fx", "Fy", "Fz", "Mx", "My", "Mz"]):
            analog_labels.append(f"{name}{k + 1}")
            analog.append(signals[j])
        corner = []
        for sx, sy in [(1, 1), (-1, 1), (-1, -1), (1, -1)]:
            corner.append(centre + rot @ np.array([sx * PLATE_HALF_X_MM, sy * PLATE_HALF_Y_MM, 0.0]))
        corners.append(np.array(corner).T)
        origins.append(origin)
        channels.append(list(range(6 * k + 1, 6 * k + 7)))
    for s in range(1, 5):
        name = f"back_s{s}_n"
        if name in cols:
            analog_labels.append(name)
            analog.append(cols[name])
    an = np.repeat(np.array(analog), spf, axis=1)[None, :, :]

    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [rate]
    c["parameters"]["POINT"]["LABELS"]["value"] = tuple(labels)
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    c["parameters"]["ANALOG"]["RATE"]["value"] = [rate * spf]
    c["parameters"]["ANALOG"]["LABELS"]["value"] = tuple(analog_labels)
    units = ["N", "N", "N", "Nmm", "Nmm", "Nmm"] * len(plates) + ["N"] * (len(analog_labels) - 6 * len(plates))
    c["parameters"]["ANALOG"]["UNITS"]["value"] = tuple(units)
    c["data"]["points"] = pts
    c["data"]["analogs"] = an
    fp = c["parameters"]["FORCE_PLATFORM"]
    fp["USED"]["value"] = np.array([len(plates)])
    fp["TYPE"]["value"] = np.array([2] * len(plates))
    fp["CORNERS"]["value"] = np.stack(corners, axis=2)
    fp["ORIGIN"]["value"] = np.array(origins).T
    fp["CHANNEL"]["value"] = np.array(channels).T
    c.write(out_path)
    return plates


def main():
    csv_path, out_dir = sys.argv[1], sys.argv[2]
    cols = read_csv(csv_path)
    plates = write(cols, f"{out_dir}/synth_two.c3d", rotated=False)
    write(cols, f"{out_dir}/synth_two_rotated.c3d", rotated=True)
    back = ezc3d.c3d(f"{out_dir}/synth_two.c3d", extract_forceplat_data=True)
    expected = []
    for k, (hoof, a, b, _) in enumerate(plates):
        pf = back["data"]["platform"][k]
        mid = (a + b) // 2
        frames = [a + (b - a) // 4, mid, b - 1 - (b - a) // 4]
        expected.append({
            "plate": k + 1,
            "hoof": hoof,
            "contact_frames": [a, b],
            "unit_position": pf["unit_position"],
            "unit_force": pf["unit_force"],
            # ezc3d's arrays are per analog sample: frame f is sample 2 f (both equal).
            "frames": [{
                "frame": f,
                "force": pf["force"][:, 2 * f].tolist(),
                "center_of_pressure": pf["center_of_pressure"][:, 2 * f].tolist(),
            } for f in frames],
        })
    with open(f"{out_dir}/expected_plates.json", "w") as f:
        json.dump(expected, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
