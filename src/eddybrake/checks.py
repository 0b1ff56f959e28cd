"""Input checks shared by the physics core: finite numbers, vectors, quaternions, 3x3 tensors.

Call them where inputs enter (FMU parameters, a scenario file, the public entry points that
validate), not in the hot loop.  Every failure raises ``ValueError`` with a message that names the
parameter (with the index of the offending component, ``r_N[1]``, ``inertia_B[1][1]``), the
allowed range and the value, as ``docs/conventions.md`` asks::

    mass_kg must be > 0 kg, got -5.0
    r_N[1] must be a finite real number [m], got nan
    q_TN must have unit norm (| |q| - 1 | <= 1e-06), got norm 1.414...: (1.0, 1.0, 0.0, 0.0)

Values are converted with ``float()`` (so ints and numpy scalars are accepted) and returned as
plain floats and tuples.  Plain floats and the standard library only.
"""
from __future__ import annotations

from collections.abc import Sequence
from math import sqrt

from .vec import Mat3, Quat, Vec3

__all__ = [
    "finite_float", "positive_float", "nonnegative_float",
    "finite_vector", "nonzero_vector", "is_unit_norm", "unit_quaternion",
    "finite_matrix3", "symmetric3", "symmetric_psd",
]

_INF = float("inf")


def _unit(unit: str) -> str:
    return f" [{unit}]" if unit else ""


def _to_float(value: object, name: str, allowed: str) -> float:
    """``float(value)`` if finite, else ``ValueError`` naming ``name`` and the ``allowed`` range."""
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):        # OverflowError: float(10**400)
        raise ValueError(f"{name} must be a finite real number{allowed}, got {value!r}") from None
    if not x - x == 0.0:                                  # NaN or +-inf
        raise ValueError(f"{name} must be a finite real number{allowed}, got {x!r}")
    return x


def finite_float(value: object, name: str, unit: str = "") -> float:
    """Return ``value`` as a float; ``ValueError`` unless it is a finite real number.

    Parameters
    ----------
    value : float
        The number (anything ``float()`` accepts).
    name : str
        Its name in the error message.
    unit : str, optional
        Its unit, for the error message.

    Returns
    -------
    float
        ``float(value)``.

    Raises
    ------
    ValueError
        Not convertible to float, NaN or infinite.
    """
    if value.__class__ is float and value - value == 0.0:   # fast path: a finite float
        return value  # type: ignore[return-value]
    return _to_float(value, name, _unit(unit))


def _lower_bound(value: object, name: str, unit: str, strict: bool) -> float:
    op = ">" if strict else ">="
    sp = f" {unit}" if unit else ""
    x = _to_float(value, name, f" {op} 0{sp}")
    if not (x > 0.0 if strict else x >= 0.0):
        raise ValueError(f"{name} must be {op} 0{sp}, got {x!r}")
    return x


def positive_float(value: object, name: str, unit: str = "") -> float:
    """Return ``value`` as a float; ``ValueError`` unless finite and > 0.

    Parameters
    ----------
    value, name, unit
        As :func:`finite_float` (message: ``"mass_kg must be > 0 kg, got -5.0"``).

    Returns
    -------
    float
        ``float(value)``.

    Raises
    ------
    ValueError
        Not a finite real number, or <= 0.
    """
    if value.__class__ is float and 0.0 < value < _INF:     # fast path
        return value  # type: ignore[return-value]
    return _lower_bound(value, name, unit, True)


def nonnegative_float(value: object, name: str, unit: str = "") -> float:
    """Return ``value`` as a float; ``ValueError`` unless finite and >= 0.

    Parameters
    ----------
    value, name, unit
        As :func:`finite_float`.

    Returns
    -------
    float
        ``float(value)``.

    Raises
    ------
    ValueError
        Not a finite real number, or < 0.
    """
    if value.__class__ is float and 0.0 <= value < _INF:    # fast path
        return value  # type: ignore[return-value]
    return _lower_bound(value, name, unit, False)


def finite_vector(value: Sequence[float], name: str, size: int = 3,
                  unit: str = "") -> tuple[float, ...]:
    """Return ``value`` as a tuple of ``size`` floats; ``ValueError`` unless all are finite.

    Parameters
    ----------
    value : sequence of float
        The vector (a 3-vector by default).
    name : str
        Its name in the error message; a bad component is named ``name[k]``.
    size : int, optional
        Required number of components (3; 4 for a quaternion, 13 for a rigid-body state).
    unit : str, optional
        Unit of the components, for the error message.

    Returns
    -------
    tuple of float
        The components as floats.

    Raises
    ------
    ValueError
        Not a sequence, wrong length, or a component that is not a finite real number.
    """
    try:
        n = len(value)
    except TypeError:
        raise ValueError(f"{name} must be a sequence of {size} finite floats{_unit(unit)}, "
                         f"got {value!r}") from None
    if n != size:
        raise ValueError(f"{name} must have {size} components, got {n}: {value!r}")
    try:
        out = tuple([float(c) for c in value])
    except (TypeError, ValueError, OverflowError):
        pass
    else:
        if sum(out) * 0.0 == 0.0:          # all finite (an overflowing sum takes the long way)
            return out
    return tuple([finite_float(c, f"{name}[{k}]", unit) for k, c in enumerate(value)])


def nonzero_vector(value: Sequence[float], name: str, unit: str = "") -> Vec3:
    """Return ``value`` as a finite, non-zero 3-vector of floats.

    Parameters
    ----------
    value : Vec3
        The vector (e.g. a position relative to the Earth's centre, a direction).
    name : str
        Its name in the error message.
    unit : str, optional
        Unit of the components, for the error message.

    Returns
    -------
    Vec3
        The components as floats.

    Raises
    ------
    ValueError
        Not a finite 3-vector (see :func:`finite_vector`), or the zero vector.
    """
    v = finite_vector(value, name, 3, unit)
    if v[0] == 0.0 and v[1] == 0.0 and v[2] == 0.0:
        raise ValueError(f"{name} must be non-zero (|{name}| > 0{' ' + unit if unit else ''}), "
                         f"got {v!r}")
    return v  # type: ignore[return-value]


#: The unit-norm rule of the project: a quaternion (or a unit axis) is accepted when its norm
#: ``n`` satisfies ``| n - 1 | <= UNIT_NORM_TOL`` (:func:`is_unit_norm`).  Read by
#: :func:`unit_quaternion`, ``rigid_body.check_state`` and the FMUs' checks of their
#: quaternion parameters and inputs and of the controller's coil-axis input.
UNIT_NORM_TOL = 1e-6


def is_unit_norm(n: float, tol: float = UNIT_NORM_TOL) -> bool:
    """Whether a norm is within ``tol`` of 1: the unit-norm rule (:data:`UNIT_NORM_TOL`).

    Parameters
    ----------
    n : float
        The norm of a quaternion or of an axis.
    tol : float, optional
        Allowed deviation from 1 (default :data:`UNIT_NORM_TOL`).

    Returns
    -------
    bool
        ``| n - 1 | <= tol`` (``False`` for NaN).

    Raises
    ------
    TypeError
        ``n`` is not a number.
    """
    return abs(n - 1.0) <= tol


def unit_quaternion(q: Sequence[float], name: str, tol: float = UNIT_NORM_TOL) -> Quat:
    """Return ``q`` as 4 finite floats with a norm within ``tol`` of 1 (not renormalised).

    Parameters
    ----------
    q : Quat
        Scalar-first quaternion.
    name : str
        Its name in the error message.
    tol : float, optional
        Allowed deviation of the norm from 1.

    Returns
    -------
    Quat
        ``q`` as floats.

    Raises
    ------
    ValueError
        Wrong length, a non-finite component, or ``| |q| - 1 | > tol``.
    """
    out = finite_vector(q, name, 4)
    n = sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3])
    if not is_unit_norm(n, tol):
        raise ValueError(f"{name} must have unit norm (| |q| - 1 | <= {tol:g}), got norm {n!r}: "
                         f"{out!r}")
    return out  # type: ignore[return-value]


def finite_matrix3(A: Sequence[Sequence[float]], name: str, unit: str = "") -> Mat3:
    """Return ``A`` as a 3x3 tuple of float rows; ``ValueError`` unless all 9 are finite.

    Parameters
    ----------
    A : Mat3
        The matrix, as 3 rows of 3.
    name : str
        Its name in the error message; a bad element is named ``name[i][j]``.
    unit : str, optional
        Unit of the elements, for the error message.

    Returns
    -------
    Mat3
        The elements as floats.

    Raises
    ------
    ValueError
        Not 3 rows of 3, or an element that is not a finite real number.
    """
    try:
        rows = [tuple(row) for row in A]
    except TypeError:
        raise ValueError(f"{name} must be a 3x3 matrix (3 rows of 3){_unit(unit)}, "
                         f"got {A!r}") from None
    if len(rows) != 3 or any(len(row) != 3 for row in rows):
        raise ValueError(f"{name} must be a 3x3 matrix (3 rows of 3){_unit(unit)}, got {A!r}")
    try:
        out = tuple([tuple([float(c) for c in row]) for row in rows])
    except (TypeError, ValueError, OverflowError):
        pass
    else:
        if (sum(out[0]) + sum(out[1]) + sum(out[2])) * 0.0 == 0.0:   # all finite
            return out  # type: ignore[return-value]
    return tuple(tuple(finite_float(rows[i][j], f"{name}[{i}][{j}]", unit) for j in range(3))
                 for i in range(3))  # type: ignore[return-value]


def symmetric3(A: Mat3, name: str, rel_tol: float = 1e-9, unit: str = "",
               reason: str = "") -> Mat3:
    """Check that a finite 3x3 matrix is symmetric to a relative tolerance; return it.

    .. math:: |A_{ij} - A_{ji}| \\le \\mathrm{rel\\_tol}\\, \\max_{kl} |A_{kl}|

    Parameters
    ----------
    A : Mat3
        A finite 3x3 matrix (see :func:`finite_matrix3`).
    name : str
        Its name in the error message.
    rel_tol : float, optional
        Allowed asymmetry relative to the largest element.
    unit : str, optional
        Unit of the elements, for the error message.
    reason : str, optional
        Why it must be symmetric, put in the message (e.g. ``"curl B = 0"``).

    Returns
    -------
    Mat3
        ``A`` unchanged.

    Raises
    ------
    ValueError
        Naming the first asymmetric pair of elements and their values.
    """
    tol = rel_tol * max(abs(c) for row in A for c in row)
    for i, j in ((0, 1), (0, 2), (1, 2)):
        if abs(A[i][j] - A[j][i]) > tol:
            why = f"{reason}; " if reason else ""
            raise ValueError(
                f"{name} must be symmetric ({why}|{name}[{i}][{j}] - {name}[{j}][{i}]| <= "
                f"{rel_tol:g} max|{name}| = {tol:g}), got {name}[{i}][{j}] = {A[i][j]!r} and "
                f"{name}[{j}][{i}] = {A[j][i]!r}{' ' + unit if unit else ''}")
    return A


def symmetric_psd(A: Sequence[Sequence[float]], name: str, unit: str = "",
                  rel_tol: float = 1e-9) -> Mat3:
    """Check a symmetric positive semi-definite 3x3 tensor (e.g. a magnetic tensor).

    Finite 3x3 (:func:`finite_matrix3`), symmetric (:func:`symmetric3`), and all principal minors
    >= 0 (a symmetric matrix is PSD iff all its principal minors, not only the leading ones, are
    >= 0), each to ``rel_tol`` times the matching power of :math:`s = \\max |A_{ij}|`:

    .. math:: A_{ii} \\ge -t s,\\quad A_{ii}A_{jj} - A_{ij}A_{ji} \\ge -t s^2,\\quad
              \\det A \\ge -t s^3

    Parameters
    ----------
    A : Mat3
        The tensor.
    name : str
        Its name in the error message.
    unit : str, optional
        Unit of the elements, for the error message.
    rel_tol : float, optional
        Relative tolerance ``t`` of the symmetry and sign checks.

    Returns
    -------
    Mat3
        ``A`` as a tuple of float rows.

    Raises
    ------
    ValueError
        Not a finite 3x3 matrix, not symmetric, or not positive semi-definite.
    """
    M = finite_matrix3(A, name, unit)
    symmetric3(M, name, rel_tol, unit)
    scale = max(abs(c) for row in M for c in row)
    tol = rel_tol * scale
    minors1 = (M[0][0], M[1][1], M[2][2])
    minors2 = tuple(M[i][i] * M[j][j] - M[i][j] * M[j][i] for i, j in ((0, 1), (0, 2), (1, 2)))
    (a, b, c), (d, e, f), (g, h, i) = M
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if min(minors1) < -tol or min(minors2) < -tol * scale or det < -tol * scale * scale:
        raise ValueError(f"{name} must be positive semi-definite (principal minors >= 0 to a "
                         f"relative {rel_tol:g}){_unit(unit)}, got {M!r} (diagonal {minors1}, "
                         f"2x2 minors {minors2}, determinant {det!r})")
    return M
