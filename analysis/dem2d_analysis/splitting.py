"""Why a growing disk splits into three (paper 2.5, figure 5b; docs/model.md §13).

A parent of radius R is replaced by n equal children that lie wholly inside
it. The largest child radius is that of the densest packing of n equal
circles in a circle: for n = 2..6 the children touch the parent and their
neighbours on a ring, ``r / R = sin(pi/n) / (1 + sin(pi/n))`` (2: 1/2); for
n = 7 six of them ring a seventh at the centre, ``r / R = 1/3`` (as for 6).
The area lost at the split is ``1 - n (r / R)^2``. Three children lose
35.4 % with the largest radius after two (0.4641): the paper's compromise.
"""
import math

#: the numbers of children the paper's figure 5b compares
CHILDREN = range(2, 8)


def child_radius_ratio(n):
    """Child over parent radius for n equal children inside the parent (2..7)."""
    if n not in CHILDREN:
        raise ValueError(f"n must be 2..7 (figure 5b), not {n!r}")
    if n == 7:
        return 1.0 / 3.0
    s = math.sin(math.pi / n)
    return s / (1.0 + s)


def area_lost(n):
    """Fraction of the parent's area the n children leave out, ``1 - n (r/R)^2``."""
    return 1.0 - n * child_radius_ratio(n) ** 2


def table():
    """``[{"n", "radius_ratio", "area_lost"}, ...]`` for n = 2..7."""
    return [{"n": n, "radius_ratio": child_radius_ratio(n), "area_lost": area_lost(n)}
            for n in CHILDREN]
