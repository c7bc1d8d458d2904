#!/usr/bin/env python3
"""Writes a torch-style .pth checkpoint from a .safetensors file, without torch.

It emulates what `torch.save(state_dict, path)` writes (torch >= 1.6 zip format):
  * a pickle (protocol 2, torch's default) in which every tensor is reduced to
    `torch._utils._rebuild_tensor_v2(storage, storage_offset, size, stride, requires_grad, backward_hooks)`
    and every storage is a persistent id `('storage', torch.<Dtype>Storage, key, 'cpu', numel)`;
  * the state_dict is a `collections.OrderedDict` with a `_metadata` attribute (so the pickle has a BUILD);
  * a zip whose records are all stored (uncompressed): `<archive>/data.pkl`, `.format_version`,
    `.storage_alignment`, `byteorder`, `data/<key>` ..., `version`; with --writer torch the data of each record is
    64-byte aligned by padding in the local header's extra field only (as PyTorchStreamWriter/miniz do), and with
    --zip64 every size/offset goes through ZIP64 extra fields and a ZIP64 end record.
The pickle is made by Python's own pickle module, independently of the TypeScript reader under test.
"""
from __future__ import annotations

import argparse
import collections
import json
import pickle
import struct
import sys
import types
import zipfile
import zlib
from typing import Any, BinaryIO

# ---- fake `torch` / `torch._utils` modules, so pickle writes the same GLOBAL opcodes torch does ----
torch_mod = types.ModuleType("torch")
utils_mod = types.ModuleType("torch._utils")
torch_mod._utils = utils_mod  # type: ignore[attr-defined]
sys.modules["torch"] = torch_mod
sys.modules["torch._utils"] = utils_mod

ST_TO_STORAGE = {
    "F32": ("FloatStorage", 4), "F16": ("HalfStorage", 2), "BF16": ("BFloat16Storage", 2),
    "F64": ("DoubleStorage", 8), "I64": ("LongStorage", 8), "I32": ("IntStorage", 4),
    "I16": ("ShortStorage", 2), "I8": ("CharStorage", 1), "U8": ("ByteStorage", 1), "BOOL": ("BoolStorage", 1),
}
STORAGE_CLASSES: dict[str, type] = {}
for _dt, (_name, _size) in ST_TO_STORAGE.items():
    _cls = type(_name, (), {"__module__": "torch"})
    setattr(torch_mod, _name, _cls)
    STORAGE_CLASSES[_dt] = _cls


def _rebuild_tensor_v2(*args: Any) -> None:  # never called: only its name is pickled
    raise RuntimeError("not torch")


_rebuild_tensor_v2.__module__ = "torch._utils"
utils_mod._rebuild_tensor_v2 = _rebuild_tensor_v2  # type: ignore[attr-defined]


class Storage:
    def __init__(self, key: str, dtype: str, data: bytes) -> None:
        self.key, self.dtype, self.data = key, dtype, data

    @property
    def numel(self) -> int:
        return len(self.data) // ST_TO_STORAGE[self.dtype][1]


class Tensor:
    def __init__(self, storage: Storage, offset: int, size: tuple[int, ...], stride: tuple[int, ...]) -> None:
        self.storage, self.offset, self.size, self.stride = storage, offset, size, stride

    def __reduce_ex__(self, protocol: int) -> tuple[Any, ...]:
        args = (self.storage, self.offset, self.size, self.stride, False, collections.OrderedDict())
        return (_rebuild_tensor_v2, args)


class TorchPickler(pickle.Pickler):
    def persistent_id(self, obj: Any) -> Any:
        if isinstance(obj, Storage):
            return ("storage", STORAGE_CLASSES[obj.dtype], obj.key, "cpu", obj.numel)
        return None


def contiguous_stride(shape: list[int]) -> tuple[int, ...]:
    stride, acc = [], 1
    for d in reversed(shape):
        stride.append(acc)
        acc *= d
    return tuple(reversed(stride))


def read_safetensors(path: str) -> list[tuple[str, str, list[int], bytes]]:
    with open(path, "rb") as f:
        (n,) = struct.unpack("<Q", f.read(8))
        header = json.loads(f.read(n))
        data = f.read()
    out = []
    for name, info in header.items():
        if name == "__metadata__":
            continue
        s, e = info["data_offsets"]
        out.append((name, info["dtype"], list(info["shape"]), data[s:e]))
    return out


def build_records(args: argparse.Namespace) -> list[tuple[str, bytes]]:
    tensors = read_safetensors(args.src)
    storages: list[Storage] = []
    sd: collections.OrderedDict[str, Tensor] = collections.OrderedDict()
    if args.one_storage:
        dtypes = {dt for _, dt, _, _ in tensors}
        if len(dtypes) != 1:
            raise SystemExit("--one-storage needs a single dtype")
        dt = dtypes.pop()
        elem = ST_TO_STORAGE[dt][1]
        blob = bytearray()
        big = Storage("0", dt, b"")
        for name, _, shape, data in tensors:
            sd[name] = Tensor(big, len(blob) // elem, tuple(shape), contiguous_stride(shape))
            blob += data
        big.data = bytes(blob)
        storages.append(big)
    else:
        for i, (name, dt, shape, data) in enumerate(tensors):
            st = Storage(str(i), dt, data)
            storages.append(st)
            sd[name] = Tensor(st, 0, tuple(shape), contiguous_stride(shape))
    if args.non_contiguous:
        name, dt, shape, data = next(t for t in tensors if len(t[2]) == 2)
        st = Storage(str(len(storages)), dt, data)
        storages.append(st)
        sd["extra.transposed"] = Tensor(st, 0, (shape[1], shape[0]), (1, shape[1]))
    if args.legacy_names:
        renamed: collections.OrderedDict[str, Tensor] = collections.OrderedDict()
        for k, v in sd.items():
            if k.startswith("dec_blocks."):
                k = "dec_blocks2." + k[len("dec_blocks."):]
            elif k.startswith("pose_head."):
                k = "head4." + k[len("pose_head."):]
            renamed[k] = v
        sd = renamed
    sd._metadata = collections.OrderedDict([("", {"version": 1})])  # type: ignore[attr-defined]
    top: Any = sd
    if args.wrap:
        top = {args.wrap: sd, "epoch": 99, "args": argparse.Namespace(lr=1e-5, model="Reloc3rRelpose(img_size=512)")}
    buf = _BytesSink()
    TorchPickler(buf, protocol=2).dump(top)
    p = args.prefix
    records = [(f"{p}/data.pkl", buf.getvalue()), (f"{p}/.format_version", b"1"),
               (f"{p}/.storage_alignment", b"64"), (f"{p}/byteorder", b"little")]
    records += [(f"{p}/data/{s.key}", s.data) for s in storages]
    records += [(f"{p}/version", b"3\n"), (f"{p}/.data/serialization_id", b"0123456789012345678901234567890123456789")]
    return records


class _BytesSink:
    def __init__(self) -> None:
        self.parts: list[bytes] = []

    def write(self, b: bytes) -> int:
        self.parts.append(bytes(b))
        return len(b)

    def getvalue(self) -> bytes:
        return b"".join(self.parts)


def write_torch_zip(out: BinaryIO, records: list[tuple[str, bytes]], zip64: bool, align: int = 64) -> None:
    """Stored records, data aligned via a local-header-only 'FB' padding field (as torch/miniz)."""
    central = []
    pos = 0
    for name, data in records:
        nb = name.encode()
        crc = zlib.crc32(data) & 0xFFFFFFFF
        z64_local = struct.pack("<HHQQ", 1, 16, len(data), len(data)) if zip64 else b""
        base = pos + 30 + len(nb) + len(z64_local)
        pad = (-(base + 4)) % align
        extra = z64_local + struct.pack("<HH", 0x4246, pad) + b"Z" * pad
        size32 = 0xFFFFFFFF if zip64 else len(data)
        out.write(struct.pack("<IHHHHHIIIHH", 0x04034B50, 45 if zip64 else 20, 0, 0, 0, 0x21,
                              crc, size32, size32, len(nb), len(extra)))
        out.write(nb + extra + data)
        central.append((nb, crc, len(data), pos))
        pos += 30 + len(nb) + len(extra) + len(data)
    cd_start = pos
    for nb, crc, size, off in central:
        if zip64:
            extra = struct.pack("<HHQQQ", 1, 24, size, size, off)
            s32, o32 = 0xFFFFFFFF, 0xFFFFFFFF
        else:
            extra, s32, o32 = b"", size, off
        rec = struct.pack("<IHHHHHHIIIHHHHHII", 0x02014B50, 45, 45 if zip64 else 20, 0, 0, 0, 0x21,
                          crc, s32, s32, len(nb), len(extra), 0, 0, 0, 0, o32)
        out.write(rec + nb + extra)
        pos += len(rec) + len(nb) + len(extra)
    cd_size = pos - cd_start
    n = len(central)
    if zip64:
        z64_at = pos
        out.write(struct.pack("<IQHHIIQQQQ", 0x06064B50, 44, 45, 45, 0, 0, n, n, cd_size, cd_start))
        out.write(struct.pack("<IIQI", 0x07064B50, 0, z64_at, 1))
        out.write(struct.pack("<IHHHHIIH", 0x06054B50, 0xFFFF, 0xFFFF, 0xFFFF, 0xFFFF, 0xFFFFFFFF, 0xFFFFFFFF, 0))
    else:
        out.write(struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, n, n, cd_size, cd_start, 0))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("src", help="input .safetensors")
    ap.add_argument("out", help="output .pth")
    ap.add_argument("--writer", choices=["torch", "zipfile"], default="torch")
    ap.add_argument("--zip64", action="store_true", help="force ZIP64 records (torch writer)")
    ap.add_argument("--prefix", default="archive", help="archive folder name inside the zip")
    ap.add_argument("--wrap", default="", help="wrap the state_dict as {WRAP: sd, ...} (old training checkpoints)")
    ap.add_argument("--legacy-names", action="store_true", help="DUSt3R-era names: dec_blocks2.*, head4.*")
    ap.add_argument("--one-storage", action="store_true", help="all tensors share one storage (storage offsets)")
    ap.add_argument("--non-contiguous", action="store_true", help="add a transposed (non-contiguous) tensor")
    args = ap.parse_args()
    records = build_records(args)
    with open(args.out, "wb") as f:
        if args.writer == "torch":
            write_torch_zip(f, records, args.zip64)
    if args.writer == "zipfile":
        with zipfile.ZipFile(args.out, "w", zipfile.ZIP_STORED) as z:
            for name, data in records:
                z.writestr(name, data)


if __name__ == "__main__":
    main()
