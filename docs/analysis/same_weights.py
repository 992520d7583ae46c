"""Whether model files hold the same weights, byte for byte: the tensors' names, dtypes, shapes
and data of each `.safetensors` file against its counterpart, leaving out the metadata (which
records the git commit and the config's path, so differs between any two runs). Standard
library only.

    python docs/analysis/same_weights.py out/table1_scratch/runs models \
        sarl group_aware group_unaware socialnce socialnce_nocl

compares `out/table1_scratch/runs/NAME/model.safetensors` with `models/NAME.safetensors`
for each NAME; exits 1 if any differs.
"""

import json
import struct
import sys
from pathlib import Path


def tensors(path: Path) -> tuple[dict, bytes]:
    """The header without `__metadata__`, and the data."""
    raw = path.read_bytes()
    (n,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8 : 8 + n])
    header.pop("__metadata__", None)
    return header, raw[8 + n :]


def first_difference(a: Path, b: Path) -> str | None:
    (ha, da), (hb, db) = tensors(a), tensors(b)
    if sorted(ha) != sorted(hb):
        return f"tensor names differ: {sorted(set(ha) ^ set(hb))[:5]}"
    for name in sorted(ha):
        ta, tb = ha[name], hb[name]
        if (ta["dtype"], ta["shape"]) != (tb["dtype"], tb["shape"]):
            return f"{name}: {ta['dtype']} {ta['shape']} against {tb['dtype']} {tb['shape']}"
        (sa, ea), (sb, eb) = ta["data_offsets"], tb["data_offsets"]
        if da[sa:ea] != db[sb:eb]:
            return f"{name}: data differ"
    return None


def main(argv: list[str]) -> int:
    if len(argv) < 3:
        print(__doc__)
        return 2
    runs, shipped, names = Path(argv[0]), Path(argv[1]), argv[2:]
    bad = 0
    for name in names:
        diff = first_difference(runs / name / "model.safetensors", shipped / f"{name}.safetensors")
        print(f"{name}: {'same weights' if diff is None else diff}")
        bad += diff is not None
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
