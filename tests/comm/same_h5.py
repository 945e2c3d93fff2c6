#!/usr/bin/env python3
"""Checks that two trajectory.h5 files hold the same run: every dataset equal bit for bit
(same dtype, shape and bytes) and every attribute equal, except the resolved configuration's
output_dir line (the two runs wrote to different directories)."""
import re
import sys

import h5py
import numpy as np


def items(path):
    found = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                data = obj[()]
                if isinstance(data, bytes):
                    data = re.sub(rb'output_dir = "[^"]*";', b"", data)
                found["dataset " + name] = np.asarray(data)
            for key, value in obj.attrs.items():
                if isinstance(value, (bytes, str)):
                    value = re.sub(r'output_dir = "[^"]*";', "", value if isinstance(value, str) else value.decode())
                found[f"attribute {name}@{key}"] = np.asarray(value)
        f.visititems(visit)
    return found


a, b = items(sys.argv[1]), items(sys.argv[2])
failures = sorted(set(a) ^ set(b))
for key in sorted(set(a) & set(b)):
    x, y = a[key], b[key]
    if x.dtype != y.dtype or x.shape != y.shape or x.tobytes() != y.tobytes():
        failures.append(key)
print(f"same_h5: {len(a)} items compared, {len(failures)} differ" + "".join(f"\n  differs: {k}" for k in failures))
sys.exit(1 if failures or not a else 0)
