"""A run directory, and a campaign of them, as Python objects.

``Run(path)`` opens what one dem2d run wrote (docs/output.md): ``config.ini``,
``energy.csv`` with ``energy_columns.csv``, ``snapshots/snap_<step>.h5``,
``probes.h5`` and ``checkpoints/ckpt_<step>.h5``. Everything is read when
first asked for, through the readers of :mod:`dem2d_analysis.io`, and kept;
snapshots are read one at a time (the last few are kept)::

    from dem2d_analysis.run import Run, Campaign
    run = Run("runs/melt")
    run.config["material.fluid"]["gamma"]       # 0.039 (parsed: bool, int, float or str)
    run.energy["kinetic"], run.columns["kinetic"]["unit"]
    s = run.snapshots[-1]; s.particles["x"], s.step, s.time, s.box
    for run in Campaign("runs/sweep").filter({"material.fluid.gamma": 0.039}): ...

``Campaign(path)`` is a directory of run directories (each one holding a
config.ini), in name order, that can be filtered by configuration values.
"""
import collections
import collections.abc
import math
import os
import re

from . import io
from .box import Box

#: File name of a complete checkpoint: ckpt_<step zero-padded to 10 digits>.h5
CHECKPOINT_RE = re.compile(r"ckpt_(\d{10})\.h5")


def split_key(key):
    """``"material.fluid.gamma"`` -> ``("material.fluid", "gamma")``: the key is
    the part after the last dot (keys have none, sections may)."""
    section, dot, name = str(key).rpartition(".")
    if not dot or not section or not name:
        raise ValueError(f"{key!r} is not SECTION.KEY")
    return section, name


def _same(value, want):
    """A configuration value matches ``want``: a callable is a predicate,
    numbers compare to 1e-12 relative, anything else by equality."""
    if callable(want):
        return bool(want(value))
    numbers = (int, float)
    if (isinstance(value, numbers) and isinstance(want, numbers)
            and not isinstance(value, bool) and not isinstance(want, bool)):
        return math.isclose(value, want, rel_tol=1e-12, abs_tol=0.0)
    return value == want


class Snapshots(collections.abc.Sequence):
    """The complete snapshots of a run, in step order, read when indexed.

    ``len()``, indexing (negative too) and slices (a list of snapshots);
    :attr:`steps` lists the steps without reading any file; each item is an
    :class:`io.Snapshot` (particles, step, time, box, mass, materials). The
    last ``keep`` snapshots read are kept in memory.
    """

    def __init__(self, paths, keep=4):
        self.paths = list(paths)
        self._keep = keep
        self._cache = collections.OrderedDict()

    def __len__(self):
        return len(self.paths)

    def __getitem__(self, index):
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self)))]
        path = self.paths[index]
        if path not in self._cache:
            self._cache[path] = io.read_snapshot(path)
            while len(self._cache) > self._keep:
                self._cache.popitem(last=False)
        self._cache.move_to_end(path)
        return self._cache[path]

    @property
    def steps(self):
        """Step of each snapshot, from the file names."""
        return [io.snapshot_step(p) for p in self.paths]

    def at_step(self, step):
        """The snapshot of ``step``; ValueError when there is none."""
        steps = self.steps
        if step not in steps:
            raise ValueError(f"no snapshot at step {step} (steps {steps[:3]}...{steps[-3:]})")
        return self[steps.index(step)]

    def __repr__(self):
        return f"<{len(self)} snapshots, steps {self.steps[:1]}..{self.steps[-1:]}>"


class Checkpoint:
    """One checkpoint file: its ``path`` and ``step``; :meth:`read` its datasets."""

    def __init__(self, path):
        m = CHECKPOINT_RE.fullmatch(os.path.basename(path))
        if not m:
            raise ValueError(f"{path}: not a ckpt_<10 digits>.h5 file name")
        self.path = path
        self.step = int(m.group(1))

    def read(self, prefix=""):
        """Every dataset whose path starts with ``prefix`` (``"contacts"``,
        ``"particles/x"``), as ``{path: array}``; the layout is docs/output.md's."""
        import h5py

        out = {}
        with io.open_hdf5(self.path) as h:
            def visit(name, obj):
                if isinstance(obj, h5py.Dataset) and name.startswith(prefix):
                    out[name] = obj[()]
            h.visititems(visit)
        return out

    def __repr__(self):
        return f"Checkpoint(step={self.step}, path={self.path!r})"


def read_probes(run_dir):
    """``run_dir/probes.h5`` as ``{probe: {dataset: array}}`` (step, time, fx,
    fy, fx_attractive, fy_attractive as steps x layers, y_edges); ``{}`` when
    the run has no layered probe."""
    import h5py

    path = os.path.join(run_dir, "probes.h5")
    if not os.path.isfile(path):
        return {}
    out = {}
    with io.open_hdf5(path) as h:
        for name, group in h.items():
            if isinstance(group, h5py.Group):
                out[name] = {k: d[()] for k, d in group.items()
                             if isinstance(d, h5py.Dataset)}
    return out


class Run:
    """One run directory; see the module docstring.

    Attributes (each read on first use):
        config       the resolved config.ini, ``{section: {key: value}}``
        energy       energy.csv as a numpy structured array (io.read_energy)
        columns      ``{name: {"unit", "role", "meaning"}}`` from energy_columns.csv
        snapshots    :class:`Snapshots`, lazily read
        probes       probes.h5 layers, ``{probe: {dataset: array}}`` or ``{}``
        checkpoints  list of :class:`Checkpoint`, in step order
        box          the :class:`~dem2d_analysis.box.Box` of ``[domain]``
    ValueError when ``path`` is not a directory with a config.ini.
    """

    def __init__(self, path):
        self.path = os.fspath(path)
        if not os.path.isfile(os.path.join(self.path, "config.ini")):
            raise ValueError(f"{self.path}: not a run directory (no config.ini)")
        self._cache = {}

    def _get(self, name, read):
        if name not in self._cache:
            self._cache[name] = read()
        return self._cache[name]

    @property
    def name(self):
        """The directory's own name."""
        return os.path.basename(os.path.normpath(self.path))

    @property
    def config(self):
        return self._get("config", lambda: io.config_dict(io.read_config(self.path)))

    @property
    def energy(self):
        return self._get("energy", lambda: io.read_energy(self.path))

    @property
    def columns(self):
        return self._get("columns", lambda: {
            c["name"]: {k: c[k] for k in ("unit", "role", "meaning")}
            for c in io.read_energy_columns(self.path)})

    @property
    def snapshots(self):
        return self._get("snapshots", lambda: Snapshots(io.list_snapshots(self.path)))

    @property
    def probes(self):
        return self._get("probes", lambda: read_probes(self.path))

    @property
    def checkpoints(self):
        def read():
            folder = os.path.join(self.path, "checkpoints")
            names = sorted(os.listdir(folder)) if os.path.isdir(folder) else []
            return [Checkpoint(os.path.join(folder, n)) for n in names
                    if CHECKPOINT_RE.fullmatch(n)]
        return self._get("checkpoints", read)

    @property
    def box(self):
        return Box.from_config(self.config)

    def value(self, key, default=KeyError):
        """The configuration value of ``"section.key"``; ``default`` when it is
        not there (KeyError without one)."""
        section, name = split_key(key)
        try:
            return self.config[section][name]
        except KeyError:
            if default is KeyError:
                raise KeyError(f"{self.path}: no {key} in config.ini") from None
            return default

    def sections(self, kind):
        """``{NAME: keys}`` of the sections ``[kind.NAME]`` (``"material"``,
        ``"group"``, ``"thermostat"``, ``"wall"``), in the file's order."""
        prefix = kind + "."
        return {s[len(prefix):]: keys for s, keys in self.config.items()
                if s.startswith(prefix)}

    def matches(self, where):
        """True when every ``{"section.key": value or predicate}`` holds."""
        missing = object()
        for key, want in where.items():
            value = self.value(key, missing)
            if value is missing or not _same(value, want):
                return False
        return True

    def __repr__(self):
        return f"Run({self.path!r})"


class Campaign(collections.abc.Sequence):
    """The run directories directly under ``path`` (those with a config.ini),
    sorted by name; an item is a :class:`Run`, by index or by name.

    ``filter(where, **kw)`` keeps the runs whose configuration matches
    ``where`` (``{"material.fluid.gamma": 0.039}``; a value may be a
    predicate) and ``kw`` (``section__key=value``, ``__`` for each dot);
    ``values("section.key")`` lists one value per run.
    """

    def __init__(self, path, runs=None):
        self.path = os.fspath(path)
        if runs is None:
            if not os.path.isdir(self.path):
                raise ValueError(f"{self.path}: no such directory")
            runs = [Run(os.path.join(self.path, n)) for n in sorted(os.listdir(self.path))
                    if os.path.isfile(os.path.join(self.path, n, "config.ini"))]
        self.runs = list(runs)

    def __len__(self):
        return len(self.runs)

    def __getitem__(self, index):
        if isinstance(index, str):
            for r in self.runs:
                if r.name == index:
                    return r
            raise KeyError(f"{self.path}: no run named {index!r}")
        if isinstance(index, slice):
            return Campaign(self.path, self.runs[index])
        return self.runs[index]

    def filter(self, where=None, **kw):
        """A Campaign of the runs that match; see the class docstring."""
        where = dict(where or {})
        where.update({k.replace("__", "."): v for k, v in kw.items()})
        return Campaign(self.path, [r for r in self.runs if r.matches(where)])

    def values(self, key):
        """``key``'s value in each run (None where it is not set)."""
        return [r.value(key, None) for r in self.runs]

    def __repr__(self):
        return f"Campaign({self.path!r}, {len(self)} runs)"
