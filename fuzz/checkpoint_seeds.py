#!/usr/bin/env python3
"""Write seed inputs for the `checkpoint_read` fuzz target into the folder given (default
fuzz/corpus/checkpoint_read): small well-formed film files (uniform, with AOVs, adaptive) in
the target's three modes (as is, resealed, header + raw payload). The seal of mode 0/1 seeds is
left zero (mode 1 reseals; mode 0 then exercises the refusal)."""
import json, struct, sys, zlib, pathlib

BATCHES = 8
ONE = 1 << 60  # the film's fixed point: 2^-60


def i128(v):
    return (v % (1 << 128)).to_bytes(16, "little")


def film(width, height, n, aovs, adaptive, version):
    header = {
        "kind": "checkpoint", "brume_version": version, "width": width, "height": height,
        "window": [0, 0, width, height], "seed": 1, "strata_spp": max(n, 1),
        "samples": [0, n], "done": n, "scene_hash": 12345,
        "inputs": [{"path": "scene.toml", "hash": "0" * 32, "bytes": 100}],
        "frame": None, "scene_file": "scene.toml", "tone": None, "aov_layers": [],
        "seconds": 0.5, "total_samples": n * width * height, "aovs": aovs,
        "adaptive": adaptive,
    }
    payload = bytearray()
    for p in range(width * height):
        payload += struct.pack("<I", n)
        payload += i128(n * ONE // 2)  # alpha
        payload += b"".join(i128(n * ONE // 4) for _ in range(3))  # rgb^2
        for b in range(BATCHES):
            k = len(range(b, n, BATCHES))
            payload += b"".join(i128(k * ONE // 2) for _ in range(3))
    if aovs:
        for p in range(width * height):
            payload += struct.pack("<I", n)
            payload += b"".join(i128(n * ONE) for _ in range(7))
    if adaptive:
        for p in range(width * height):
            payload += struct.pack("<Q", 1000 + p)
    return json.dumps(header, separators=(",", ":")).encode(), bytes(payload)


def file_bytes(js, payload):
    packed = zlib.compress(payload, 1)
    out = b"BRUMEFLM" + struct.pack("<II", 1, len(js)) + js
    out += struct.pack("<Q", len(packed)) + packed
    return out + bytes(16)


def main():
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "fuzz/corpus/checkpoint_read")
    out.mkdir(parents=True, exist_ok=True)
    cargo = pathlib.Path(__file__).resolve().parents[1] / "Cargo.toml"
    version = next(l.split('"')[1] for l in cargo.read_text().splitlines()
                   if l.startswith("version"))
    for name, args in {"uniform": (2, 1, 3, False, False), "aovs": (1, 2, 2, True, False),
                       "adaptive": (2, 2, 9, False, True), "empty": (1, 1, 0, False, False)}.items():
        js, payload = film(*args, version)
        (out / f"seed-{name}-0").write_bytes(b"\x00" + file_bytes(js, payload))
        (out / f"seed-{name}-1").write_bytes(b"\x01" + file_bytes(js, payload))
        (out / f"seed-{name}-2").write_bytes(b"\x02" + js + b"\x00" + payload)


main()
