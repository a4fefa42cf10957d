"""Archives built to exhaust memory or time, each refused by `reward-studio analyze` with the
unpack limit named, under a 512 MiB address-space limit (issue 38).

    python3 tests/python/check_limits.py target/debug/reward-studio

The five inputs are made here, cheaply: the 4 GiB of zeros as 64 gzip members of 64 MiB each
(one member compressed once, repeated: a multi-member gzip file reads as one stream), the zip
entries written by hand. Each run prints its time; the release binary's are in
docs/measurements.md ("Unpack limits").
"""
import gzip
import os
import resource
import struct
import subprocess
import sys
import tarfile
import tempfile
import time
import zlib

ADDRESS_SPACE_BYTES = 512 << 20
# A bound on a hung run, not a speed target: the debug binary inflates 2 GiB in ~10 s here.
TIMEOUT_SECS = 120


def zeros_gz(total_bytes):
    member = gzip.compress(b"\0" * (64 << 20), compresslevel=9)
    return member * (total_bytes // (64 << 20))


def tar_header(name, size, kind=tarfile.REGTYPE):
    info = tarfile.TarInfo(name)
    info.size = size
    info.type = kind
    return info.tobuf(format=tarfile.USTAR_FORMAT)


def zip_of(entries):
    """A zip of (name, raw deflate data, crc, declared size) entries, written by hand."""
    out = bytearray()
    central = bytearray()
    for name, data, crc, size in entries:
        name = name.encode()
        offset = len(out)
        out += struct.pack("<IHHHHHIIIHH", 0x04034B50, 20, 0, 8, 0, 0, crc, len(data),
                           size, len(name), 0) + name + data
        central += struct.pack("<IHHHHHHIIIHHHHHII", 0x02014B50, 20, 20, 0, 8, 0, 0, crc,
                               len(data), size, len(name), 0, 0, 0, 0, 0, offset) + name
    out += central
    out += struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, len(entries), len(entries), len(central),
                       len(out) - len(central), 0)
    return bytes(out)


def raw_deflate(data):
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    return c.compress(data) + c.flush()


def inputs():
    zeros = zeros_gz(4 << 30)
    yield "zeros.gz", zeros, "would unpack to more than 2 GiB"
    yield "member.tar.gz", gzip.compress(tar_header("logs/zeros.log", 4 << 30) + b"\0" * 4096), \
        "logs/zeros.log would unpack to more than 2 GiB"
    hello = raw_deflate(b"hello")
    yield "declares-4gib.zip", zip_of([("a.log", hello, zlib.crc32(b"hello"), 0xFFFFFFF0)]), \
        "a.log would unpack to more than 2 GiB"
    chunk = raw_deflate(b"\0" * (256 << 20))
    crc = zlib.crc32(b"\0" * (256 << 20))
    yield "bomb.zip", zip_of([(f"{k}.log", chunk, crc, 256 << 20) for k in range(100)]), \
        "would unpack to more than 2 GiB"
    yield "pax.tar", tar_header("PaxHeaders/a", 1 << 30, tarfile.XHDTYPE) + b"\0" * 4096, \
        "a tar PAX record of 1073741824 bytes, more than the 1 MiB one may hold"


def limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE_BYTES, ADDRESS_SPACE_BYTES))


def main():
    cli = os.path.abspath(sys.argv[1])
    failures = 0
    with tempfile.TemporaryDirectory() as folder:
        for name, data, expected in inputs():
            path = os.path.join(folder, name)
            with open(path, "wb") as f:
                f.write(data)
            del data
            started = time.monotonic()
            result = subprocess.run([cli, "analyze", path], capture_output=True, text=True,
                                    preexec_fn=limit_memory, timeout=TIMEOUT_SECS)
            secs = time.monotonic() - started
            ok = result.returncode not in (0, -6, -9, 134, 137) and expected in result.stderr \
                and "panicked" not in result.stderr and "memory allocation" not in result.stderr
            print(f"{'ok  ' if ok else 'FAIL'} {name:18} {os.path.getsize(path):>10} bytes "
                  f"refused in {secs:5.2f} s (exit {result.returncode})")
            if not ok:
                failures += 1
                print(result.stderr[-2000:])
            os.remove(path)
    if failures:
        sys.exit(f"{failures} input(s) were not refused with the limit named")


if __name__ == "__main__":
    main()
