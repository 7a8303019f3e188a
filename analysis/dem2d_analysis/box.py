"""The simulation box of a run: its ``[domain]`` and, for neighbour searches, a freud box.

dem2d's domain is the rectangle ``[xmin, xmax] x [ymin, ymax]`` [m]; an axis
is periodic or bounded by rigid, non-attracting edge walls. freud centres its
boxes on the origin (``[-L/2, L/2)``), so :meth:`Box.points` shifts positions
by the domain's centre before they go to freud; freud queries only periodic
boxes, so a walled axis gets a gap that no queried pair crosses
(:meth:`Box.to_freud`).
"""
import dataclasses
import math

import numpy as np


def _bool(value):
    if isinstance(value, bool):
        return value
    text = str(value).strip().lower()
    if text not in ("true", "false"):
        raise ValueError(f"not a boolean: {value!r}")
    return text == "true"


@dataclasses.dataclass(frozen=True)
class Box:
    """The domain ``[xmin, xmax] x [ymin, ymax]`` [m] and its periodic axes."""
    xmin: float
    xmax: float
    ymin: float
    ymax: float
    periodic_x: bool = False
    periodic_y: bool = False

    def __post_init__(self):
        for k in ("xmin", "xmax", "ymin", "ymax"):
            if not math.isfinite(getattr(self, k)):
                raise ValueError(f"box {k} is not finite")
        if not (self.xmax > self.xmin and self.ymax > self.ymin):
            raise ValueError(f"box [{self.xmin}, {self.xmax}] x [{self.ymin}, {self.ymax}] is empty")

    @classmethod
    def from_config(cls, config):
        """The box of a configuration: ``config["domain"]`` with xmin..ymax and
        periodic_x, periodic_y (a dict of sections, as :attr:`Run.config`, or a
        configparser). ValueError when [domain] or one of its edges is missing."""
        if "domain" not in config:
            raise ValueError("the configuration has no [domain]")
        d = config["domain"]
        try:
            edges = {k: float(d[k]) for k in ("xmin", "xmax", "ymin", "ymax")}
        except KeyError as e:
            raise ValueError(f"[domain] has no {e.args[0]}") from None
        return cls(**edges, periodic_x=_bool(d.get("periodic_x", False)),
                   periodic_y=_bool(d.get("periodic_y", False)))

    @property
    def Lx(self):
        """Width [m]."""
        return self.xmax - self.xmin

    @property
    def Ly(self):
        """Height [m]."""
        return self.ymax - self.ymin

    @property
    def area(self):
        """Area [m^2] (per unit thickness, a volume in m^3)."""
        return self.Lx * self.Ly

    @property
    def centre(self):
        """Centre (x, y) [m]."""
        return 0.5 * (self.xmin + self.xmax), 0.5 * (self.ymin + self.ymax)

    def points(self, x, y):
        """Positions as freud wants them: (N, 3) float64 ``[x - cx, y - cy, 0]``,
        wrapped into ``[-L/2, L/2)`` along periodic axes."""
        cx, cy = self.centre
        p = np.zeros((len(x), 3))
        p[:, 0] = np.asarray(x, float) - cx
        p[:, 1] = np.asarray(y, float) - cy
        for axis, (periodic, length) in enumerate(((self.periodic_x, self.Lx),
                                                    (self.periodic_y, self.Ly))):
            if periodic:
                p[:, axis] = (p[:, axis] + 0.5 * length) % length - 0.5 * length
        return p

    def to_freud(self, r_max=0.0):
        """A 2D ``freud.box.Box`` for pair queries up to ``r_max`` [m].

        freud's queries need a periodic box, so along a walled axis the box
        is made ``2 r_max`` longer than the domain: the points keep their
        places and no pair closer than r_max wraps across the gap. Along a
        periodic axis it is the domain's length. :meth:`freud_area` gives its
        area (an RDF normalised by it is rescaled to the domain's).
        """
        import freud

        Lx, Ly = self.freud_lengths(r_max)
        # freud's queries take one image of each point: a reach past half a periodic side is refused
        for axis, side in (("x", Lx), ("y", Ly)):
            if r_max > 0 and 2 * r_max >= side:
                raise ValueError(f"a neighbour search to {r_max:.6g} m does not fit the periodic box's {axis} side "
                                 f"of {side:.6g} m (it must stay below half of it): the disks are too large for "
                                 "this box, or the range is")
        return freud.box.Box(Lx=Lx, Ly=Ly, is2D=True)

    def freud_lengths(self, r_max=0.0):
        """The lengths (Lx, Ly) [m] of :meth:`to_freud`'s box."""
        if not r_max >= 0:
            raise ValueError("r_max must be >= 0")
        pad = 2.0 * r_max * 1.001 + 1e-12 * max(self.Lx, self.Ly)
        return (self.Lx if self.periodic_x else self.Lx + pad,
                self.Ly if self.periodic_y else self.Ly + pad)

    def freud_area(self, r_max=0.0):
        """Area [m^2] of :meth:`to_freud`'s box."""
        Lx, Ly = self.freud_lengths(r_max)
        return Lx * Ly
