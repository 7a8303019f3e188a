"""The sum block in front of every HDF5 file dem2d writes (checkpoints,
snapshots, probes.h5; include/dem2d/h5util.h): the first 512 bytes, the
HDF5 user block, hold

    dem2d sum 1
    length <bytes of the whole file>
    crc32c <8 hex digits: CRC-32C of bytes 512 .. the end>

NUL-padded. The tests read it, check it, and recompute it after they have
changed a file on purpose (``edit``, ``reseal``), so that dem2d sees a file
whose checksum matches and its other checks must find what was changed.
"""
import contextlib
import os

import h5py

SUM_BYTES = 512
MAGIC = b"dem2d sum 1"


def _table():
    t = []
    for b in range(256):
        r = b
        for _ in range(8):
            r = (r >> 1) ^ (0x82F63B78 if r & 1 else 0)
        t.append(r)
    return t


_TABLE = _table()


def crc32c(data, crc=0):
    """CRC-32C (Castagnoli) of bytes, extending ``crc`` (that of the bytes before)."""
    r = crc ^ 0xFFFFFFFF
    t = _TABLE
    for b in data:
        r = (r >> 8) ^ t[(r ^ b) & 0xFF]
    return r ^ 0xFFFFFFFF


assert crc32c(b"123456789") == 0xE3069283


def block(length, crc):
    """The sum block dem2d writes for a file of that length and checksum."""
    text = b"%s\nlength %d\ncrc32c %08x\n" % (MAGIC, length, crc)
    return text + b"\0" * (SUM_BYTES - len(text))


def read(path):
    """``(length, crc)`` that the file's sum block states; ValueError if it has none."""
    with open(path, "rb") as f:
        head = f.read(SUM_BYTES)
    if not head.startswith(MAGIC + b"\n"):
        raise ValueError(f"{path}: no dem2d sum block")
    lines = head.rstrip(b"\0").split(b"\n")
    length, crc = int(lines[1].split()[1]), int(lines[2].split()[1], 16)
    if block(length, crc) != head:
        raise ValueError(f"{path}: a damaged sum block")
    return length, crc


def verify(path):
    """Whether the file's bytes match its sum block."""
    data = open(path, "rb").read()
    try:
        length, crc = read(path)
    except ValueError:
        return False
    return length == len(data) and crc == crc32c(data[SUM_BYTES:])


def reseal(path):
    """Recompute the sum block of a file changed on purpose (it must have one)."""
    with open(path, "rb") as f:
        head = f.read(SUM_BYTES)
    if not head.startswith(MAGIC + b"\n"):
        raise ValueError(f"{path}: no dem2d sum block to recompute (not written by a dem2d with sum blocks)")
    data = open(path, "rb").read()
    with open(path, "r+b") as f:
        f.write(block(len(data), crc32c(data[SUM_BYTES:])))
        f.flush()
        os.fsync(f.fileno())


def seal(path):
    """Write the sum block of a file made with ``userblock_size=SUM_BYTES``
    (a test's own HDF5 file, as dem2d would seal it)."""
    data = open(path, "rb").read()
    with open(path, "r+b") as f:
        f.write(block(len(data), crc32c(data[SUM_BYTES:])))


@contextlib.contextmanager
def edit(path):
    """``with edit(path) as h:`` an h5py file open for change, resealed after."""
    with h5py.File(path, "r+") as h:
        yield h
    reseal(path)
