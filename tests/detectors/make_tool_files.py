#!/usr/bin/env python3
"""Writes the recordings fixture's detections (tests/data/recordings/trial1/mmpose)
again in the files of two other tools, for tests/detectors/tool_formats_test.cc:

  OUT/sleap/cN.analysis.h5          SLEAP analysis HDF5, as SLEAP writes it
  OUT/sleap_untransposed/cN.analysis.h5   the same without the MATLAB transposition
  OUT/dlc/cN.csv, OUT/dlc/cN.h5     DeepLabCut multi-animal (individuals subject,
                                    bystander, and a "single" unique bodypart)
  OUT/dlc_single/cN.csv, .h5        DeepLabCut single-animal (the subject only)
  OUT/bad/*.h5                      files that must be refused (see bad_files)

Usage: make_tool_files.py FIXTURE_TRIAL_DIR OUT_DIR (Debian's /usr/bin/python3 with
python3-h5py, python3-pandas, python3-tables).

The layouts follow the tools' writers:
- SLEAP (sleap/info/write_tracking_h5.py): in memory tracks (frames, nodes, 2,
  tracks), track_occupancy (tracks, frames) uint8, point_scores (frames, nodes,
  tracks), instance_scores (frames, tracks), node_names / track_names as
  bytes; each array is written np.transpose'd "since MATLAB expects
  column-major" unless transposition is turned off. Missing points are NaN.
- DeepLabCut (deeplabcut/pose_estimation_*/predict_videos.py): a DataFrame with
  MultiIndex columns (scorer, [individuals,] bodyparts, coords = x, y,
  likelihood), index = frame number, saved with
  to_hdf(key="df_with_missing", format="table") and to_csv.
In the MMPose file of camera c1 the bystander is instance 0 and the subject
instance 1; elsewhere the subject is the only instance. A keypoint with score 0
is missing (NaN) in every output.
"""
import json
import os
import sys
import warnings

import h5py
import numpy as np
import pandas as pd

warnings.simplefilter("ignore")  # PyTables' NaturalNameWarning for "df_with_missing"

NODES = ["neck", "head", "rwrist", "lwrist", "hip", "nose"]  # the fixture's FILE_ORDER
CAMS = ["c1", "c2", "c3"]
SCORER = "DLC_resnet50_fixtureDec22shuffle1_1000"


def read_mmpose(trial, cam):
    """[frame][person] -> (xy (nodes, 2), scores (nodes,)), persons = (subject, bystander|None)."""
    frames = json.load(open(os.path.join(trial, "mmpose", cam + ".json")))
    out = []
    for fr in frames:
        inst = fr["instances"]
        people = []
        for i in inst:
            xy = np.array(i["keypoints"], dtype=float)
            s = np.array(i["keypoint_scores"], dtype=float)
            xy[s == 0] = np.nan
            people.append((xy, s))
        subject = people[-1]
        bystander = people[0] if len(people) > 1 else None
        out.append((subject, bystander))
    return out


def write_sleap(path, frames, transpose):
    T, N, K = len(frames), len(NODES), 2  # track 0 = bystander, track 1 = subject
    tracks = np.full((T, N, 2, K), np.nan)
    occupancy = np.zeros((K, T), dtype=np.uint8)
    scores = np.full((T, N, K), np.nan)
    instance_scores = np.full((T, K), np.nan)
    for t, (subject, bystander) in enumerate(frames):
        for k, person in ((0, bystander), (1, subject)):
            if person is None:
                continue
            xy, s = person
            tracks[t, :, :, k] = xy
            scores[t, :, k] = np.where(np.isnan(xy[:, 0]), np.nan, s)
            occupancy[k, t] = 1
            instance_scores[t, k] = float(np.nanmean(s))
    data = {"tracks": tracks, "track_occupancy": occupancy, "point_scores": scores,
            "instance_scores": instance_scores}
    with h5py.File(path, "w") as f:
        for key, val in data.items():
            f.create_dataset(key, data=np.transpose(val) if transpose else val,
                             compression="gzip", compression_opts=9)
        # A list of bytes (h5py: variable-length strings); the untransposed file
        # gets a fixed-length array instead, so that both string kinds are read.
        names = [n.encode() for n in NODES]
        f.create_dataset("node_names", data=names if transpose else np.array(names, dtype="S"))
        f.create_dataset("track_names", data=[b"track_0", b"track_1"])
        f.create_dataset("video_path", data="fixture/" + os.path.basename(path))


def write_dlc(stem, frames, multi):
    T = len(frames)
    individuals = ["subject", "bystander"] if multi else [None]
    columns, rows = [], [[] for _ in range(T)]
    for ind in individuals:
        for n, node in enumerate(NODES):
            for coord in ("x", "y", "likelihood"):
                columns.append((SCORER, ind, node, coord) if multi else (SCORER, node, coord))
            for t, (subject, bystander) in enumerate(frames):
                person = subject if ind in (None, "subject") else bystander
                if person is None:
                    rows[t] += [np.nan, np.nan, np.nan]
                else:
                    xy, s = person
                    rows[t] += [xy[n, 0], xy[n, 1], s[n]]
    if multi:  # DeepLabCut's unique bodyparts: individual "single"
        for coord in ("x", "y", "likelihood"):
            columns.append((SCORER, "single", "board_corner", coord))
        for t in range(T):
            rows[t] += [10.0 + t, 20.0, 0.99]
    names = ["scorer", "individuals", "bodyparts", "coords"] if multi else \
        ["scorer", "bodyparts", "coords"]
    df = pd.DataFrame(np.array(rows), columns=pd.MultiIndex.from_tuples(columns, names=names))
    df.to_hdf(stem + ".h5", key="df_with_missing", format="table", mode="w")
    df.to_csv(stem + ".csv")


def bad_files(out, frames):
    """One defect each: tracks for 5 nodes with 6 node_names, no track_occupancy,
    an occupancy of the wrong shape, a point score of 1.5, and a DataFrame in
    pandas' "fixed" format (DeepLabCut writes "table"); and 2-node files written
    untransposed, with and without the track_names that tell the layouts apart."""
    bad = os.path.join(out, "bad")
    os.makedirs(bad, exist_ok=True)
    good = os.path.join(bad, "good.h5")
    write_sleap(good, frames, True)

    def variant(name, edit):
        path = os.path.join(bad, name)
        with h5py.File(good, "r") as src, h5py.File(path, "w") as dst:
            for key in src:
                dst.create_dataset(key, data=src[key][()])
            edit(dst)

    def five_nodes(f):
        data = f["tracks"][()]
        del f["tracks"]
        f.create_dataset("tracks", data=data[:, :, :5, :])

    def no_occupancy(f):
        del f["track_occupancy"]

    def occupancy_shape(f):
        del f["track_occupancy"]
        f.create_dataset("track_occupancy", data=np.ones((3, 2), dtype=np.uint8))

    def score(f):
        data = f["point_scores"][()]
        data[1, 2, 3] = 1.5  # track 1 (subject), node 2 (rwrist), frame 3
        del f["point_scores"]
        f.create_dataset("point_scores", data=data)

    def two_nodes(name, with_track_names):
        # Untransposed (frames, nodes, 2, tracks) with the first 2 nodes: 4 frames
        # and 2 tracks, a shape that also reads as SLEAP's transposed layout.
        with h5py.File(good, "r") as src, h5py.File(os.path.join(bad, name), "w") as dst:
            dst.create_dataset("tracks", data=np.transpose(src["tracks"][()])[:, :2, :, :])
            dst.create_dataset("track_occupancy", data=np.transpose(src["track_occupancy"][()]))
            dst.create_dataset("point_scores", data=np.transpose(src["point_scores"][()])[:, :2, :])
            dst.create_dataset("node_names", data=src["node_names"][()][:2])
            if with_track_names:
                dst.create_dataset("track_names", data=src["track_names"][()])

    two_nodes("sleap_two_nodes_untransposed.h5", True)
    two_nodes("sleap_two_nodes_ambiguous.h5", False)
    variant("sleap_five_nodes.h5", five_nodes)
    variant("sleap_no_occupancy.h5", no_occupancy)
    variant("sleap_occupancy_shape.h5", occupancy_shape)
    variant("sleap_score.h5", score)
    pd.DataFrame(np.zeros((2, 3)), columns=["a", "b", "c"]).to_hdf(
        os.path.join(bad, "dlc_fixed.h5"), key="df_with_missing", format="fixed", mode="w")


def main():
    trial, out = sys.argv[1], sys.argv[2]
    for d in ("sleap", "sleap_untransposed", "dlc", "dlc_single"):
        os.makedirs(os.path.join(out, d), exist_ok=True)
    for cam in CAMS:
        frames = read_mmpose(trial, cam)
        write_sleap(os.path.join(out, "sleap", cam + ".analysis.h5"), frames, True)
        write_sleap(os.path.join(out, "sleap_untransposed", cam + ".analysis.h5"), frames, False)
        write_dlc(os.path.join(out, "dlc", cam), frames, True)
        write_dlc(os.path.join(out, "dlc_single", cam), frames, False)
    bad_files(out, read_mmpose(trial, "c1"))


if __name__ == "__main__":
    main()
