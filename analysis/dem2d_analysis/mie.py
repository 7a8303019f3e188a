"""The dem2d pair law of docs/model.md §2, vectorised over numpy arrays.

For two disks with ``sigma = r_i + r_j`` [m] and effective surface energy
``g = gamma * correction`` [J/m^2]:

* separated, ``sigma <= r < r_cut = cutoff_factor * sigma``: the Mie 6/7 law
  ``w = -A r^-6 + B r^-7`` with ``A = 7 g sigma^7``, ``B = 6 g sigma^8``
  (paper eqs 1, 12, 13), i.e. ``w = g sigma (-7 s^6 + 6 s^7)``, ``s = sigma / r``;
* overlapping, ``r < sigma``: ``w = -g sigma + k (sigma - r)^2 / 2`` with
  ``k = stiffness_factor * 42 g / sigma`` (paper eq 4);
* ``r >= r_cut``: nothing.

With ``shift`` the value ``w(r_cut)`` of the Mie branch is subtracted for all
``r < r_cut``; the shift is counted in the Mie part. Energies are in J (per
unit thickness: ``g sigma`` is J/m^2 * m), forces in N with **positive =
repulsive** (``F = -dw/dr``), stiffnesses ``d^2w/dr^2`` in N/m.
"""
import math

import numpy as np

#: Contact stiffness of the 6/7 law in units of g / sigma: w''(sigma) = 6*7 g / sigma.
K_MIE = 42.0


def coefficients(sigma, g):
    """Mie coefficients ``(A, B)`` of one pair: A = 7 g sigma^7 [J m^6], B = 6 g sigma^8 [J m^7]."""
    sigma = np.asarray(sigma, dtype=float)
    return 7.0 * g * sigma**7, 6.0 * g * sigma**8


def contact_stiffness(sigma, g, stiffness_factor=4.0):
    """Spring constant of the overlap branch, ``stiffness_factor * 42 g / sigma`` [N/m]."""
    return stiffness_factor * K_MIE * np.asarray(g, float) / np.asarray(sigma, float)


def _check(r, sigma, g, stiffness_factor, cutoff_factor):
    r = np.asarray(r, dtype=float)
    sigma = np.asarray(sigma, dtype=float)
    g = np.asarray(g, dtype=float)
    if np.any(~np.isfinite(r)) or np.any(r < 0):
        raise ValueError("r must be finite and >= 0")
    if np.any(~(sigma > 0)) or np.any(~np.isfinite(sigma)):
        raise ValueError("sigma must be finite and > 0")
    if np.any(~(g >= 0)) or np.any(~np.isfinite(g)):
        raise ValueError("g must be finite and >= 0")
    if np.any(~(np.asarray(stiffness_factor, float) > 0)):
        raise ValueError("stiffness_factor must be > 0")
    if np.any(~(np.asarray(cutoff_factor, float) > 1)):
        raise ValueError("cutoff_factor must be > 1")
    return r, sigma, g


def _mie(s, g, sigma):
    """Mie branch energy g sigma (-7 s^6 + 6 s^7) at s = sigma / r."""
    return g * sigma * s**6 * (6.0 * s - 7.0)


def energy_parts(r, sigma, g, stiffness_factor=4.0, cutoff_factor=6.0,
                 shift=False):
    """Pair energy split into ``(mie, spring)`` [J], broadcast over the inputs.

    ``mie`` holds the -A/B terms (``-g sigma`` on the overlap branch) and the
    cutoff shift; ``spring`` holds ``k (sigma - r)^2 / 2``. Both are zero for
    ``r >= cutoff_factor * sigma``. ValueError on r < 0, sigma <= 0, g < 0,
    stiffness_factor <= 0 or cutoff_factor <= 1.
    """
    r, sigma, g = _check(r, sigma, g, stiffness_factor, cutoff_factor)
    inside = r < cutoff_factor * sigma
    overlap = r < sigma
    s = sigma / np.maximum(r, sigma)          # <= 1, the overlap branch uses s = 1
    mie = _mie(s, g, sigma)                   # = -g sigma where overlapping
    if np.any(shift):
        mie = mie - np.where(shift, _mie(1.0 / np.asarray(cutoff_factor, float),
                                         g, sigma), 0.0)
    k = contact_stiffness(sigma, g, stiffness_factor)
    spring = np.where(overlap, 0.5 * k * (sigma - r)**2, 0.0)
    zero = np.zeros(np.broadcast(r, sigma, g).shape)
    return np.where(inside, mie, zero), np.where(inside, spring, zero)


def energy(r, sigma, g, stiffness_factor=4.0, cutoff_factor=6.0, shift=False):
    """Pair energy w(r) [J]: Mie part plus spring part, see :func:`energy_parts`."""
    mie, spring = energy_parts(r, sigma, g, stiffness_factor, cutoff_factor,
                               shift)
    return mie + spring


def force(r, sigma, g, stiffness_factor=4.0, cutoff_factor=6.0):
    """Pair force ``-dw/dr`` [N], positive = repulsive.

    Separated: ``42 g s^7 (s - 1)`` (negative, attractive); overlapping:
    ``k (sigma - r)``; zero from the cutoff on. The shift does not change it.
    """
    r, sigma, g = _check(r, sigma, g, stiffness_factor, cutoff_factor)
    s = sigma / np.maximum(r, sigma)
    f = np.where(r < sigma,
                 contact_stiffness(sigma, g, stiffness_factor) * (sigma - r),
                 K_MIE * g * s**7 * (s - 1.0))
    return np.where(r < cutoff_factor * sigma, f, 0.0)


def stiffness(r, sigma, g, stiffness_factor=4.0, cutoff_factor=6.0):
    """Second derivative ``d^2w/dr^2`` [N/m].

    Separated: ``42 g s^7 (8 s - 7) / r`` (``42 g / sigma`` at contact);
    overlapping: ``k``; zero from the cutoff on. Discontinuous at r = sigma.
    """
    r, sigma, g = _check(r, sigma, g, stiffness_factor, cutoff_factor)
    rr = np.maximum(r, sigma)
    s = sigma / rr
    k = np.where(r < sigma, contact_stiffness(sigma, g, stiffness_factor),
                 K_MIE * g * s**7 * (8.0 * s - 7.0) / rr)
    return np.where(r < cutoff_factor * sigma, k, 0.0)


def separation_energy(sigma, g, n_neighbours=2):
    """Energy to pull a disk off ``n_neighbours`` contacts at r = sigma to infinity [J].

    Each contact holds ``-w(sigma) = g sigma``, so ``E_sep = n g sigma``; with
    the paper's two neighbours ``E_sep = 2 g sigma`` (eq 8). ValueError on
    sigma <= 0, g < 0 or a negative neighbour count.
    """
    if not sigma > 0 or not g >= 0 or n_neighbours < 0:
        raise ValueError("need sigma > 0, g >= 0 and n_neighbours >= 0")
    return n_neighbours * g * sigma


def gamma_from_separation(e_sep, sigma):
    """Surface energy from a two-neighbour separation energy, ``E_sep / (2 sigma)`` [J/m^2] (eq 9)."""
    if not sigma > 0:
        raise ValueError("sigma must be > 0")
    return e_sep / (2.0 * sigma)


def curves(sigma=1.0, gamma=0.039, correction=1.0, stiffness_factor=4.0,
           cutoff_factor=6.0, r=None, n=600):
    """Energy, force and stiffness along r for the paper's figures 3 and 4.

    Defaults are the paper's d = 1 m, gamma = 0.039 J/m^2. ``r`` defaults to
    ``n`` points from 0.9 sigma to 3 sigma. Returns a dict of arrays
    ``r`` [m], ``energy`` [J], ``force`` [N, positive = repulsive],
    ``stiffness`` [N/m].
    """
    if r is None:
        r = np.linspace(0.9 * sigma, 3.0 * sigma, n)
    g = gamma * correction
    kw = dict(stiffness_factor=stiffness_factor, cutoff_factor=cutoff_factor)
    return {"r": np.asarray(r, float),
            "energy": energy(r, sigma, g, **kw),
            "force": force(r, sigma, g, **kw),
            "stiffness": stiffness(r, sigma, g, **kw)}


PAIR_KEYS = ("gamma", "correction", "cutoff_factor", "stiffness_factor",
             "energy_shift")
MATERIAL_DEFAULTS = {"correction": 1.0, "cutoff_factor": 6.0,
                     "stiffness_factor": 4.0, "energy_shift": False}


def pair_parameters(a, b, override=None):
    """Pair-law parameters of materials ``a`` and ``b`` (dicts of material keys).

    Mixing rules: gamma = sqrt(gA gB), correction = sqrt(cA cB),
    cutoff_factor = max, stiffness_factor = sqrt(sA sB), energy_shift = either;
    then the keys of ``override`` (a ``[pair.A.B]`` block) replace the mixed
    values. Missing material keys take the config defaults. Returns a dict
    with :data:`PAIR_KEYS` and ``g = gamma * correction``.
    """
    a = {**MATERIAL_DEFAULTS, **a}
    b = {**MATERIAL_DEFAULTS, **b}
    p = {"gamma": math.sqrt(a["gamma"] * b["gamma"]),
         "correction": math.sqrt(a["correction"] * b["correction"]),
         "cutoff_factor": max(a["cutoff_factor"], b["cutoff_factor"]),
         "stiffness_factor": math.sqrt(a["stiffness_factor"]
                                       * b["stiffness_factor"]),
         "energy_shift": bool(a["energy_shift"] or b["energy_shift"])}
    for k, v in (override or {}).items():
        if k not in PAIR_KEYS:
            raise ValueError(f"unknown pair key {k!r} (allowed {PAIR_KEYS})")
        p[k] = v
    p["g"] = p["gamma"] * p["correction"]
    return p
