#!/usr/bin/python3
"""Convert OccWorld / VAD nuScenes info pickles to an occ_infos.json the studio reads.

    scripts/convert_nuscenes_infos.py --split train=nuscenes_infos_train.pkl \
        --split val=nuscenes_infos_val.pkl -o data/occ3d/occ_infos.json

The pickles hold, per sample, `token`, `timestamp` (microseconds), `ego2global_*`,
`lidar2ego_*`, `gt_ego_fut_trajs` (per-step offsets in the LiDAR frame), `gt_ego_fut_cmd`
(one-hot right/left/straight), `gt_boxes`, `gt_names`, `gt_velocity`, `gt_agent_fut_trajs`, ...
These fields are copied as they are into the frames of the JSON (docs/DATA.md, "Converting real
nuScenes / Occ3D infos"); the studio converts them to its ego frame when it reads the dataset, so
there is one implementation of the frame conventions, in C++.

Pickles can run arbitrary code when loaded, so this script uses a restricted unpickler that only
rebuilds numpy arrays, dtypes and scalars and a few builtin containers; anything else stops the
conversion with an error naming the refused global. Needs only Debian's python3-numpy.
"""

import argparse
import collections
import json
import math
import os
import pickle
import sys
import tempfile

import numpy as np

# Globals a nuScenes info pickle legitimately references: numpy array/dtype/scalar
# reconstruction (numpy 1.x and 2.x module paths, protocol <= 4 and 5) and plain containers.
ALLOWED_GLOBALS = {
    ("numpy", "ndarray"),
    ("numpy", "dtype"),
    ("numpy.core.multiarray", "_reconstruct"),
    ("numpy.core.multiarray", "scalar"),
    ("numpy.core.numeric", "_frombuffer"),
    ("numpy._core.multiarray", "_reconstruct"),
    ("numpy._core.multiarray", "scalar"),
    ("numpy._core.numeric", "_frombuffer"),
    ("collections", "OrderedDict"),
    ("builtins", "set"),
    ("builtins", "frozenset"),
    ("builtins", "complex"),
    ("_codecs", "encode"),  # protocol 2 stores bytes as _codecs.encode(str, 'latin1')
}

# Per-sample fields copied into the JSON frame (the VAD/OccWorld dialect of docs/DATA.md).
COPIED_FIELDS = (
    "ego2global_translation",
    "ego2global_rotation",
    "lidar2ego_translation",
    "lidar2ego_rotation",
    "gt_ego_fut_trajs",
    "gt_ego_fut_masks",
    "gt_ego_fut_cmd",
    "gt_boxes",
    "gt_names",
    "gt_velocity",
    "gt_agent_fut_trajs",
    "gt_agent_fut_masks",
    "gt_attrs",
    "instance_inds",
    "gt_ins_tokens",
    "instance_tokens",
    "can_bus",
    "ego_speed",
)


class ConversionError(Exception):
    pass


class RestrictedUnpickler(pickle.Unpickler):
    def __init__(self, file, where):
        super().__init__(file)
        self.where = where

    def find_class(self, module, name):
        if (module, name) in ALLOWED_GLOBALS:
            return super().find_class(module, name)
        raise ConversionError(
            f"{self.where}: refusing to load global '{module}.{name}' (only numpy arrays and "
            "plain containers are allowed in an info pickle)")


def load_pickle(path):
    try:
        with open(path, "rb") as f:
            return RestrictedUnpickler(f, path).load()
    except OSError as e:
        raise ConversionError(f"{path}: cannot read: {e.strerror}")
    except (pickle.UnpicklingError, EOFError, ValueError, TypeError) as e:
        raise ConversionError(f"{path}: not a readable pickle: {e}")


def to_json(value):
    """numpy values -> plain JSON values; NaN/inf become null, which the reader takes as an unknown
    box velocity and rejects by field name anywhere else."""
    if isinstance(value, np.ndarray):
        return to_json(value.tolist())
    if isinstance(value, np.generic):
        return to_json(value.item())
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, set, frozenset)):
        return [to_json(v) for v in value]
    return value


def samples_by_scene(data, where):
    """Yields (scene_name, [sample, ...]) in time order for the layouts OccWorld and VAD use."""
    infos = data["infos"] if isinstance(data, dict) and "infos" in data else data
    groups = collections.OrderedDict()
    if isinstance(infos, dict):
        # OccWorld: {scene_name: [samples...]}.
        for key, samples in infos.items():
            if not isinstance(samples, (list, tuple)):
                raise ConversionError(f"{where}: scene {key!r} does not hold a list of samples")
            for s in samples:
                name = s.get("scene_name", key) if isinstance(s, dict) else key
                groups.setdefault(str(name), []).append(s)
    elif isinstance(infos, (list, tuple)):
        # VAD / mmdet3d: a flat list of samples, each naming its scene.
        for i, s in enumerate(infos):
            if not isinstance(s, dict):
                raise ConversionError(f"{where}: sample {i} is not a dict")
            name = s.get("scene_name") or s.get("scene_token")
            if name is None:
                raise ConversionError(f"{where}: sample {i} has neither 'scene_name' nor 'scene_token'")
            groups.setdefault(str(name), []).append(s)
    else:
        raise ConversionError(f"{where}: expected a dict with 'infos' or a list of samples, "
                              f"found {type(infos).__name__}")
    for name, samples in groups.items():
        for i, s in enumerate(samples):
            if not isinstance(s, dict):
                raise ConversionError(f"{where}: scene {name} sample {i} is not a dict")
            for key in ("token", "timestamp", "ego2global_translation", "ego2global_rotation"):
                if key not in s:
                    raise ConversionError(f"{where}: scene {name} sample {i} has no '{key}'")
        samples.sort(key=lambda s: int(s["timestamp"]))
        yield name, samples


def convert_sample(sample):
    frame = {"token": str(sample["token"]), "timestamp_us": int(sample["timestamp"])}
    for key in COPIED_FIELDS:
        if key in sample:
            frame[key] = to_json(sample[key])
    return frame


def convert(splits, box_format):
    scenes = collections.OrderedDict()
    split_names = collections.OrderedDict()
    warned_tokens = False
    for split, path in splits:
        names = split_names.setdefault(split, [])
        for name, samples in samples_by_scene(load_pickle(path), path):
            if name in scenes:
                raise ConversionError(f"{path}: scene {name} appears in more than one input")
            if not name.startswith("scene-") and not warned_tokens:
                print(f"convert_nuscenes_infos: {path}: samples carry no 'scene_name'; scenes are "
                      "named by scene token, so gts/<scene_token>/<token>/labels.npz is expected",
                      file=sys.stderr)
                warned_tokens = True
            scenes[name] = [convert_sample(s) for s in samples]
            names.append(name)
    return {
        "format": "occ-infos",
        "version": 1,
        "box_format": box_format,
        "splits": split_names,
        "scenes": [{"name": n, "frames": f} for n, f in scenes.items()],
    }


def write_atomic(path, doc):
    """Writes doc to path through a temporary file in the same folder and a rename, so that a
    reader never sees half a file; the file gets the mode a plain open() would give (0666 less
    the umask), not mkstemp's 0600."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    umask = os.umask(0)
    os.umask(umask)
    fd, tmp = tempfile.mkstemp(prefix=".occ_infos.", dir=folder)
    try:
        os.fchmod(fd, 0o666 & ~umask)
        with os.fdopen(fd, "w") as f:
            json.dump(doc, f, allow_nan=False, separators=(",", ":"))
            f.write("\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def main(argv):
    parser = argparse.ArgumentParser(
        description="Convert OccWorld/VAD nuscenes_infos_*.pkl files to the studio's occ_infos.json "
                    "(put it beside gts/ in the Occ3D folder).")
    parser.add_argument("--split", action="append", required=True, metavar="NAME=PKL",
                        help="a split name and its info pickle, e.g. train=nuscenes_infos_train.pkl "
                             "(repeat for each split)")
    parser.add_argument("-o", "--output", required=True,
                        help="output JSON, normally <occ3d root>/occ_infos.json")
    parser.add_argument("--box-format", choices=("wlh_second", "lwh"), default="wlh_second",
                        help="how gt_boxes store size and yaw: wlh_second = mmdet3d < 1.0 "
                             "(VAD, OccWorld; default), lwh = mmdet3d >= 1.0")
    args = parser.parse_args(argv)
    splits = []
    for item in args.split:
        name, sep, path = item.partition("=")
        if not sep or not name or not path:
            parser.error(f"--split expects NAME=PKL, got {item!r}")
        splits.append((name, path))
    try:
        doc = convert(splits, args.box_format)
        write_atomic(args.output, doc)
    except ConversionError as e:
        print(f"convert_nuscenes_infos: error: {e}", file=sys.stderr)
        return 1
    frames = sum(len(s["frames"]) for s in doc["scenes"])
    print(f"convert_nuscenes_infos: wrote {args.output}: {len(doc['scenes'])} scenes, "
          f"{frames} frames, splits " + ", ".join(f"{k} ({len(v)})" for k, v in doc["splits"].items()))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
