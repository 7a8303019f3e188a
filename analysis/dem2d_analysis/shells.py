"""The close-packed lattice sums of the paper's 3.1 (figures 6 and 7).

A probe disk lies at a flat surface of a fixed hexagonal close packing of
equal disks of diameter ``d`` (``sigma = d`` for every pair), in a hollow of
the surface row, touching two of its disks. It is pulled away to infinity
against the Mie 6/7 law ``w(r) = -A r^-6 + B r^-7``, ``A = 7 g sigma^7``,
``B = 6 g sigma^8`` (docs/model.md §2; ``g = gamma * correction``); the work is
``W = -sum_j w(r_j)`` over the fixed disks j, whatever the path (the law is
conservative). One shell, the two disks it touches, gives ``W = 2 g sigma``
(paper eq 8): 1 J with the paper's gamma = 1 J/m^2 and d = 0.5 m.

Geometry and shells. Lattice vectors ``a1 = (d, 0)``, ``a2 = (d/2, d sqrt(3)/2)``;
a site is ``P + q a1 + r a2`` with P the probe's centre (the site the probe
would hold in the next row) and integers q, r; the fixed half-lattice is
``r <= -1`` (``r = -1`` is the surface row) and the distance from the probe
is ``d sqrt(q^2 + q r + r^2)``. **Shell k** is the hexagonal ring k of the
packing around the probe's site, cut by the surface: the fixed disks at
``k`` lattice steps from it, ``(|q| + |r| + |q + r|) / 2 = k``. It holds
``3k - 1`` disks: 2 in each of the rows ``r = -1 .. -(k-1)`` (at the ring's
sides; in the surface row at ``x = +-(k - 1/2) d``) and ``k + 1`` in row
``r = -k`` (the ring's bottom edge). ``K`` shells together are a half
hexagon around the probe: K rows, 2K disks at the surface, K + 1 at the
bottom, ``K (3K + 1) / 2`` disks. Shell 1 is the probe's two neighbours,
the derivation's geometry (paper figure 2).

What the numbers say (``dem2d-analysis shells``): 1 shell 1 J; 2 shells
125.9 %, 3 130.7 %, 4 132.0 %, 5 132.5 %, 10 132.89 %; the infinite
half-lattice 132.93 %, the paper's "132.9 %". The paper reads "132.9 % for
4 shells or more" off its figure 7; in this geometry 4 shells hold 132.0 %
and the shells beyond the fourth add 0.9 % (a thirty-sixth of the
long-range part), "negligible" on that figure's scale. The other readings
of a shell do not reach 132.9 % by 4 shells either: all disks within K d
of the probe are the same disks as K shells up to K = 6 (ring k lies
between k sqrt(3)/2 and k d), and rows parallel to the surface make one
shell a whole row, which is not 1 J. 132.9 % is the infinite lattice's
value, reached (to the rounding) from 9 shells on.

Cut-off law. With the attraction cut at ``r_c = cutoff * sigma`` (force
zero from r_c on, docs/model.md §2) the work the pull does is
``W = sum_{r_j < r_c} (w(r_c) - w(r_j))``: the force's work, i.e. the
energies shifted to zero at r_c, whether or not the run shifts them (an
unshifted energy jumps at r_c, where no force acts). Ratios are over the
one-shell work of the same law, ``2 (g sigma + w(r_c))``.
"""
import math

import numpy as np

#: Particle density of the close packing of disks of diameter d, times d^2.
CLOSE_PACKING_DENSITY = 2.0 / math.sqrt(3.0)


def pair_energy(n, g=1.0, sigma=1.0):
    """Mie 6/7 energy ``g sigma s^6 (6 s - 7)`` [J] at ``r = sigma sqrt(n)``, ``s = n^-1/2``.

    ``n = (r / sigma)^2``: on the lattice the integer ``q^2 + q r + r^2``,
    so the contact value ``-g sigma`` is exact.
    """
    n = np.asarray(n, float)
    return g * sigma * n**-3.0 * (6.0 * n**-0.5 - 7.0)


def _work(n, g, sigma, cutoff):
    """Work to pull the probe off fixed disks at squared distances ``n``."""
    if cutoff is None:
        return float(-np.sum(pair_energy(n, g, sigma)))
    n = n[n < cutoff * cutoff]
    return float(np.sum(pair_energy(cutoff * cutoff, g, sigma) - pair_energy(n, g, sigma)))


def _check(cutoff):
    if cutoff is not None and not (math.isfinite(cutoff) and cutoff > 1):
        raise ValueError(f"cutoff must be a number > 1 (in sigma), not {cutoff!r}")


def shell_sites(kmax):
    """The fixed disks of shells 1..kmax, as integer arrays ``(q, r, n, k)``.

    ``n = q^2 + q r + r^2`` (squared distance from the probe in d^2) and
    ``k`` the shell; see the module docstring. ValueError when kmax < 1.
    """
    if int(kmax) != kmax or kmax < 1:
        raise ValueError(f"kmax must be a whole number >= 1, not {kmax!r}")
    kmax = int(kmax)
    q, r = np.meshgrid(np.arange(-2 * kmax, 2 * kmax + 1), np.arange(-kmax, 0))
    q, r = q.ravel(), r.ravel()
    k = (np.abs(q) + np.abs(r) + np.abs(q + r)) // 2
    keep = k <= kmax
    q, r, k = q[keep], r[keep], k[keep]
    return q, r, q * q + q * r + r * r, k


def half_lattice(radius):
    """Squared distances ``n`` (in d^2) of every fixed disk of the infinite
    half-lattice within ``radius`` d of the probe (``n <= radius^2``)."""
    rows = np.arange(-int(math.ceil(2.0 * radius / math.sqrt(3.0))), 0)   # row r at depth r sqrt(3)/2
    out = []
    for r in rows:
        half = math.sqrt(max(radius * radius - 0.75 * r * r, 0.0))
        q = np.arange(math.floor(-r / 2 - half), math.ceil(-r / 2 + half) + 1)
        n = q * q + q * r + r * r
        out.append(n[n <= radius * radius])
    return np.concatenate(out)


def shell_works(kmax=10, gamma=1.0, d=0.5, correction=1.0, cutoff=None):
    """Work [J] to pull the probe off 1, 2, .. kmax shells: a list of kmax values.

    ``gamma`` [J/m^2], ``d`` [m], ``cutoff`` in sigma (None: the uncut law).
    ``shell_works(1)[0] == 2 gamma d`` (the paper's 1 J).
    """
    _check(cutoff)
    g, sigma = gamma * correction, d
    _, _, n, k = shell_sites(kmax)
    return [_work(n[k <= K], g, sigma, cutoff) for K in range(1, kmax + 1)]


def limit_work(gamma=1.0, d=0.5, correction=1.0, cutoff=None, radius=400.0):
    """Work [J] to pull the probe off the infinite half-lattice.

    With a cutoff the sum is finite. Uncut, the disks within ``radius`` d are
    summed and the rest added as a uniform half-plane of the close packing's
    density, ``rho pi g sigma (7 / (4 x^4) - 6 / (5 x^5))`` at ``x = radius``
    (its own error is of order x^-5: 1e-13 g sigma at the default 400).
    """
    _check(cutoff)
    g, sigma = gamma * correction, d
    if cutoff is not None:
        return _work(half_lattice(cutoff), g, sigma, cutoff)
    x = float(radius)
    tail = CLOSE_PACKING_DENSITY * math.pi * g * sigma * (7.0 / (4.0 * x**4) - 6.0 / (5.0 * x**5))
    return _work(half_lattice(x), g, sigma, None) + tail


def one_shell_work(gamma=1.0, d=0.5, correction=1.0, cutoff=None):
    """Work [J] to pull the probe off its two neighbours: ``2 g sigma`` uncut,
    ``2 (g sigma + w(r_c))`` with a cutoff."""
    _check(cutoff)
    g = gamma * correction
    if cutoff is None:
        return 2.0 * g * d
    return 2.0 * float(pair_energy(cutoff * cutoff, g, d) - pair_energy(1.0, g, d))


def cutoff_for_ratio(ratio, kmax=None, upper=60.0):
    """The smallest cutoff (in sigma) at which the cut law's work, over its own
    one-shell work, reaches ``ratio``: on ``kmax`` shells, or the infinite
    half-lattice when kmax is None. The ratio rises with the cutoff (each
    term ``w(r_c) - w(r_j)`` grows with r_c, and disks come in at zero), so
    the answer is unique. ValueError when the uncut law itself stays below
    ``ratio`` (or needs a cutoff beyond ``upper``)."""
    from scipy.optimize import brentq

    if kmax is None:
        n_all = half_lattice(upper)
    else:
        n_all = shell_sites(kmax)[2]

    def excess(c):
        return (_work(n_all, 1.0, 1.0, c) / one_shell_work(1.0, 1.0, 1.0, c)) - ratio

    if ratio <= 1.0:
        return 1.0                 # the two neighbours alone; any cutoff > 1
    if excess(upper) < 0:
        raise ValueError(f"the ratio {ratio} is not reached by a cutoff up to {upper} sigma"
                         + ("" if kmax is None else f" on {kmax} shells"))
    # up to sqrt(3) sigma (the next disks) the ratio is 1
    return float(brentq(excess, math.sqrt(3.0), upper, xtol=1e-10, rtol=1e-12))


class ShellSums:
    """The lattice sums of the paper's 3.1, a compute object.

    ``ShellSums(kmax=10, gamma=1, d=0.5, cutoff=None).compute()`` sets:
        K              shell counts 1..kmax
        n_disks        fixed disks in K shells, K (3K + 1) / 2
        work           work to pull the probe off K shells [J]
        ratio          work over the one-shell work of the same law
        one_shell_work 2 g sigma uncut [J]
        limit_work     the infinite half-lattice's work [J]
        limit          limit_work over one_shell_work (132.93 % uncut)
    """

    def __init__(self, kmax=10, gamma=1.0, d=0.5, correction=1.0, cutoff=None):
        _check(cutoff)
        shell_sites(kmax)
        if not (gamma > 0 and d > 0 and correction > 0):
            raise ValueError("gamma, d and correction must be > 0")
        self.kmax, self.gamma, self.d = int(kmax), float(gamma), float(d)
        self.correction = float(correction)
        self.cutoff = None if cutoff is None else float(cutoff)

    def compute(self, system=None):
        """Sum the shells (``system`` is not used: the lattice is analytic)."""
        kw = dict(gamma=self.gamma, d=self.d, correction=self.correction, cutoff=self.cutoff)
        _, _, _, k = shell_sites(self.kmax)
        self.K = list(range(1, self.kmax + 1))
        self.n_disks = [int(np.sum(k <= K)) for K in self.K]
        self.work = shell_works(self.kmax, **kw)
        self.one_shell_work = one_shell_work(**kw)
        self.ratio = [w / self.one_shell_work for w in self.work]
        self.limit_work = limit_work(**kw)
        self.limit = self.limit_work / self.one_shell_work
        return self

    def to_dict(self):
        """The results as plain numbers (the ``--json`` of ``dem2d-analysis shells``)."""
        return {"shells": [{"K": K, "n_disks": n, "ratio": r, "work": w}
                           for K, n, r, w in zip(self.K, self.n_disks, self.ratio, self.work)],
                "limit": self.limit, "limit_work": self.limit_work,
                "one_shell_work": self.one_shell_work,
                "gamma": self.gamma, "d": self.d, "correction": self.correction,
                "cutoff": self.cutoff}
