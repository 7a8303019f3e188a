"""Reading and writing dem2d files.

A run directory holds ``config.ini`` (the resolved configuration),
``energy.csv`` (one row per logged step) and ``snapshots/snap_<step>.h5``.
Units are SI throughout (m, s, kg, J, N; unit thickness in 2D).
"""
import configparser
import dataclasses
import math
import os
import re

import numpy as np

#: The columns of energy.csv come from the run itself: its header, and
#: ``energy_columns.csv`` beside it with each column's unit and meaning
#: (read_energy_columns). These are read as integers:
_INT_COLUMNS = ("step", "n_particles", "neighbour_builds")
#: The motions of the particle files and snapshots, by their code.
MOTIONS = ("free", "fixed", "prescribed")
#: File name of a complete snapshot: snap_<step zero-padded to 10 digits>.h5
SNAPSHOT_RE = re.compile(r"snap_(\d{10})\.h5")


def _as_str(value):
    """HDF5 strings come back as str, bytes or numpy bytes; return str."""
    if isinstance(value, (bytes, np.bytes_)):
        return value.decode("utf-8")
    return str(value)


def read_energy(run_dir):
    """Read ``run_dir/energy.csv`` into a numpy structured array.

    Fields are named by the header; ``step`` and ``n_particles`` are int64,
    the rest float64 (time in s, energies in J, momenta in kg m/s).
    A last row cut short (a run killed while it wrote, a full disk) is left
    out with a warning on stderr naming the file and line; the rows before
    it are read. Raises ValueError, naming the file and line, when the file
    is missing, has no header or no complete data row, or a row before the
    last is not one of the header's numbers.
    """
    import sys

    path = os.path.join(run_dir, "energy.csv")
    if not os.path.isfile(path):
        raise ValueError(f"{path}: no such file")
    try:
        with open(path, encoding="utf-8", errors="strict") as f:
            lines = f.read().split("\n")
    except (OSError, UnicodeDecodeError) as e:
        raise ValueError(f"{path}: cannot be read as text ({e})") from None
    header = lines[0].strip()
    if not header:
        raise ValueError(f"{path}: empty file (no header)")
    names = header.split(",")
    if len(set(names)) != len(names) or not all(names):
        raise ValueError(f"{path}:1: the header is not a list of distinct column names")
    body = [(k + 2, line) for k, line in enumerate(lines[1:]) if line.strip()]
    dtype = [(name, np.int64 if name in _INT_COLUMNS else np.float64) for name in names]
    # the usual case, every row whole, at numpy's speed; row by row only to find what is wrong
    try:
        table = np.loadtxt([line for _, line in body], delimiter=",", dtype=np.float64, ndmin=2) if body else None
        if table is not None and table.shape == (len(body), len(names)):
            out = np.empty(len(body), dtype=dtype)
            for k, name in enumerate(names):
                out[name] = table[:, k]
            return out
    except ValueError:
        pass
    numbers = []
    for n, (line_no, line) in enumerate(body):
        fields = line.split(",")
        try:
            if len(fields) != len(names):
                raise ValueError(f"{len(fields)} fields where the header has {len(names)}")
            values = [float(v) for v in fields]
        except ValueError as e:
            if n == len(body) - 1:
                sys.stderr.write(f"dem2d-analysis: warning: {path}:{line_no}: the last row is cut short "
                                 f"({str(e).split(':')[0]}); it is left out, the {len(numbers)} rows before it "
                                 "are read\n")
                break
            raise ValueError(f"{path}:{line_no}: not a row of the log ({e})") from None
        numbers.append(values)
    if not numbers:
        raise ValueError(f"{path}: no data row")
    out = np.empty(len(numbers), dtype=dtype)
    table = np.array(numbers, dtype=np.float64)
    for k, name in enumerate(names):
        out[name] = table[:, k]
    return out


def read_energy_columns(run_dir):
    """The columns of ``run_dir/energy.csv`` as the engine describes them.

    Returns a list of dicts with keys ``name``, ``unit``, ``role`` and
    ``meaning``, in the order of the log's header, from
    ``run_dir/energy_columns.csv``. The role is ``state`` (a quantity at the
    logged step), ``out`` or ``in`` (an account of energy that left the
    system or was put in since the start; ``balance`` is total + out - in),
    ``wall`` or ``probe``. Raises ValueError when the file is missing or
    malformed.
    """
    import csv

    path = os.path.join(run_dir, "energy_columns.csv")
    if not os.path.isfile(path):
        raise ValueError(f"{path}: no such file")
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows or rows[0] != ["name", "unit", "role", "meaning"]:
        raise ValueError(f"{path}: header is not name,unit,role,meaning")
    roles = ("state", "out", "in", "wall", "probe")
    bad = [k + 2 for k, r in enumerate(rows[1:])
           if len(r) != 4 or not r[0] or not r[1] or r[2] not in roles]
    if bad:
        raise ValueError(f"{path}: line {bad[0]} is not name,unit,role,meaning "
                         f"with a role of {', '.join(roles)}")
    return [dict(name=r[0], unit=r[1], role=r[2], meaning=r[3]) for r in rows[1:]]


def list_snapshots(run_dir):
    """Sorted paths of the complete snapshots ``run_dir/snapshots/snap_*.h5``.

    Files whose name does not match ``snap_<10 digits>.h5`` (temporaries)
    are left out. Returns an empty list when there is no snapshot folder.
    """
    folder = os.path.join(run_dir, "snapshots")
    if not os.path.isdir(folder):
        return []
    names = sorted(n for n in os.listdir(folder) if SNAPSHOT_RE.fullmatch(n))
    return [os.path.join(folder, n) for n in names]


def snapshot_step(path):
    """Step number encoded in a snapshot file name; ValueError if none."""
    m = SNAPSHOT_RE.fullmatch(os.path.basename(path))
    if not m:
        raise ValueError(f"{path}: not a snap_<10 digits>.h5 file name")
    return int(m.group(1))


@dataclasses.dataclass
class Snapshot:
    """One snapshot: root attributes and the arrays of /particles and /materials.

    ``particles`` maps dataset name to array (x, y in m; vx, vy in m/s;
    omega in rad/s; radius in m; fx, fy in N; pe in J; id, material, motion,
    group integers). ``materials`` maps dataset name to array, ``name`` as a
    list of str; ``groups`` the names of the groups (``group`` indexes them,
    -1 for none).
    """
    path: str
    step: int
    time: float
    config: str
    version: str
    seed: int
    attrs: dict
    particles: dict
    materials: dict
    units: dict
    groups: list = dataclasses.field(default_factory=list)

    @property
    def kernels(self):
        """The pair kernels' instruction set that computed it (portable,
        avx2, avx512), None when the file does not record one."""
        k = self.attrs.get("kernels")
        return None if k is None else _as_str(k)

    @property
    def n(self):
        """Number of particles."""
        for key in ("id", "x"):
            if key in self.particles:
                return len(self.particles[key])
        return 0

    @property
    def box(self):
        """The domain as a :class:`~dem2d_analysis.box.Box`, from the ``[domain]``
        of the configuration the snapshot was written under; None without one."""
        from .box import Box

        sections = config_dict(self.config)
        return Box.from_config(sections) if "domain" in sections else None

    @property
    def mass(self):
        """Mass of each particle [kg]: its material's density times pi r^2
        (unit thickness, docs/model.md §1)."""
        density = np.asarray(self.materials["density"], float)
        return density[self.particles["material"]] * np.pi * self.particles["radius"] ** 2


#: the sum block in front of every HDF5 file dem2d writes (include/dem2d/h5util.h): the first
#: 512 bytes hold "dem2d sum 1", the file's length and the CRC-32C of the bytes after them
SUM_BYTES = 512
SUM_MAGIC = b"dem2d sum 1"


def verify_sum(path):
    """Check an HDF5 file of dem2d against its sum block, as dem2d does
    before it reads one: ValueError naming the file when the block is
    missing or its length or CRC-32C does not match the bytes."""
    import crc32c

    try:
        size = os.path.getsize(path)
        with open(path, "rb") as f:
            head = f.read(SUM_BYTES)
            if not head.startswith(SUM_MAGIC + b"\n"):
                raise ValueError(f"{path}: not a dem2d HDF5 file (no sum block): damaged, or not written by dem2d")
            try:
                lines = head.rstrip(b"\0").split(b"\n")
                length, want = int(lines[1].split()[1]), int(lines[2].split()[1], 16)
            except (IndexError, ValueError):
                raise ValueError(f"{path}: its sum block is damaged") from None
            if length != size:
                raise ValueError(f"{path}: {size} bytes where its sum block says {length}: cut or damaged")
            crc = 0
            while True:
                chunk = f.read(1 << 22)
                if not chunk:
                    break
                crc = crc32c.crc32c(chunk, crc)
    except OSError as e:
        raise ValueError(f"{path}: cannot be read: {e.strerror or e}") from None
    if crc != want:
        raise ValueError(f"{path}: its bytes do not match their CRC-32C ({crc:08x}, the file says {want:08x}): "
                         "damaged")


def open_hdf5(path):
    """An HDF5 file of dem2d, verified (:func:`verify_sum`) and open for
    reading; ValueError naming it when it is damaged or HDF5 cannot read it."""
    import h5py

    verify_sum(path)
    try:
        return h5py.File(path, "r")
    except OSError as e:
        raise ValueError(f"{path}: HDF5 cannot open it ({e})") from None


def read_snapshot(path):
    """Read one HDF5 snapshot into a :class:`Snapshot`, checked against its
    sum block first. ValueError, naming the file, when it is damaged or
    lacks /particles."""
    try:
        return _read_snapshot(path)
    except (KeyError, TypeError, OSError, AttributeError) as e:
        raise ValueError(f"{path}: not a dem2d snapshot that can be read ({e})") from None


def _read_snapshot(path):
    with open_hdf5(path) as h:
        attrs = {k: h.attrs[k] for k in h.attrs}
        if "particles" not in h:
            raise ValueError(f"{path}: group /particles is missing")
        particles = {k: d[()] for k, d in h["particles"].items()}
        units = {k: _as_str(d.attrs["units"])
                 for k, d in h["particles"].items() if "units" in d.attrs}
        materials = {}
        if "materials" in h:
            materials = {k: d[()] for k, d in h["materials"].items()}
            if "name" in materials:
                materials["name"] = [_as_str(s) for s in materials["name"]]
        groups = []
        if "groups" in h and "name" in h["groups"]:
            groups = [_as_str(s) for s in h["groups/name"][()]]
    return Snapshot(path=path,
                    step=int(attrs.get("step", -1)),
                    time=float(attrs.get("time", math.nan)),
                    config=_as_str(attrs.get("config", "")),
                    version=_as_str(attrs.get("version", "")),
                    seed=int(attrs.get("seed", -1)),
                    attrs=attrs, particles=particles, materials=materials,
                    units=units, groups=groups)


def read_config(run_dir):
    """Parse ``run_dir/config.ini`` (the resolved configuration) with configparser.

    Interpolation is off and keys keep their case. Raises ValueError, naming
    the file, when it is missing or not such a configuration.
    """
    path = os.path.join(run_dir, "config.ini")
    if not os.path.isfile(path):
        raise ValueError(f"{path}: no such file")
    cp = configparser.ConfigParser(interpolation=None,
                                   inline_comment_prefixes=(";", "#"))
    cp.optionxform = str
    try:
        with open(path, encoding="utf-8") as f:
            cp.read_file(f, path)
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: not the text of a configuration (byte {e.start} is not UTF-8)") from None
    except configparser.Error as e:
        raise ValueError(f"{path}: not a configuration dem2d wrote ({str(e).splitlines()[0]})") from None
    return cp


def parse_value(text):
    """A value of config.ini as Python: true/false as bool, whole numbers as
    int, other numbers as float, anything else (auto, names, paths) as str."""
    t = text.strip()
    if t in ("true", "false"):
        return t == "true"
    if re.fullmatch(r"[+-]?\d+", t):
        return int(t)
    try:
        return float(t)
    except ValueError:
        return t


def config_dict(config):
    """A configuration as ``{section: {key: value}}`` with :func:`parse_value`'d values.

    ``config`` is a configparser (:func:`read_config`) or the text of a
    config.ini (a snapshot's ``config`` attribute); comment lines are skipped.
    """
    if isinstance(config, str):
        text = config
        config = configparser.ConfigParser(interpolation=None,
                                           inline_comment_prefixes=(";", "#"))
        config.optionxform = str
        config.read_string(text)
    return {name: {k: parse_value(v) for k, v in config[name].items()}
            for name in config.sections()}


def _format_value(v):
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v)


def write_config(path, sections):
    """Write an INI file from ``{section: {key: value}}``.

    Booleans become true/false, floats their shortest round-trip repr.
    Returns ``path``.
    """
    with open(path, "w") as f:
        for name, keys in sections.items():
            f.write(f"[{name}]\n")
            for k, v in keys.items():
                f.write(f"{k} = {_format_value(v)}\n")
            f.write("\n")
    return path


def write_particles_csv(path, x, y, radius, material, vx=None, vy=None,
                        omega=None, motion=None, group=None, id=None):
    """Write a particle file ``x,y,radius,material[,vx,vy,omega,motion,group,id]``.

    x, y, radius in m, vx, vy in m/s, omega in rad/s; material by name,
    motion as free|fixed|prescribed and group by name ("" for none; str
    sequences); id whole numbers >= 0. Numbers are written with 17
    significant digits so they round-trip exactly. Returns ``path``.
    """
    cols = {"x": x, "y": y, "radius": radius, "material": material}
    for name, val in (("vx", vx), ("vy", vy), ("omega", omega),
                      ("motion", motion), ("group", group), ("id", id)):
        if val is not None:
            cols[name] = val
    n = len(x)
    if any(len(v) != n for v in cols.values()):
        raise ValueError("particle columns differ in length")
    if id is not None and (len(set(int(i) for i in id)) != n or min(id, default=0) < 0):
        raise ValueError("ids must be unique whole numbers >= 0")

    def fmt(v):
        if isinstance(v, str):
            return v
        if isinstance(v, (int, np.integer)):
            return str(int(v))
        return "%.17g" % v

    with open(path, "w") as f:
        f.write(",".join(cols) + "\n")
        for i in range(n):
            f.write(",".join(fmt(c[i]) for c in cols.values()) + "\n")
    return path


def write_snapshot_csv(snapshot, path):
    """Write a :class:`Snapshot` as a particle file dem2d reads back whole.

    Every column dem2d reads: x, y, radius, material (by name), vx, vy,
    omega, motion (free|fixed|prescribed), group (by name, empty for none)
    and id, in the snapshot's order (by id), to 17 significant digits. A run
    whose ``[particles] file`` is this file starts from the snapshot's
    particles with their ids; contact histories are not in a snapshot (a run
    started with ``[particles] from`` the run's directory keeps them).
    Returns ``path``.
    """
    p = snapshot.particles
    names = snapshot.materials.get("name")
    if names is None:
        raise ValueError(f"{snapshot.path}: no /materials/name to name the materials by")
    group = p.get("group", np.full(len(p["id"]), -1))
    if np.any(group >= len(snapshot.groups)):
        raise ValueError(f"{snapshot.path}: a group index has no name in /groups/name")
    return write_particles_csv(
        path, p["x"], p["y"], p["radius"], [names[m] for m in p["material"]],
        vx=p["vx"], vy=p["vy"], omega=p["omega"],
        motion=[MOTIONS[m] for m in p["motion"]],
        group=[snapshot.groups[g] if g >= 0 else "" for g in group],
        id=[int(i) for i in p["id"]])
