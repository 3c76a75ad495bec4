"""Small compiled 3-vector and rotation helpers shared by the kinematics and dynamics kernels.

Vectors are passed as 3-tuples or length-3 arrays and returned as 3-tuples, so the kernels run without
heap allocation; ``at``, ``put``, ``matvec_at`` and ``z_axis`` read and write row b of a per-body array in
place (a view ``a[b]`` or a slice assignment ``a[b] = v`` costs more, inside a kernel, than the arithmetic).
Helpers called only from Python (rot_rpy, rot_to_quat) are plain numpy: loading
a compiled function from numba's cache costs more at start-up than they ever take. Quaternions are unit,
scalar last: [x, y, z, w].
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import jitcache as _jitcache  # noqa: F401  (numba's cache folder set before any kernel is compiled or loaded)
from .description import rot_rpy  # plain numpy, with the description that reads angles without numba

__all__ = [
    "add",
    "at",
    "copy_into",
    "cross",
    "dot",
    "inlined",
    "matvec",
    "matvec_at",
    "matvec_n",
    "put",
    "quat_to_rot",
    "rot_mul_T",
    "rot_rpy",
    "rot_to_quat",
    "rotation_vector",
    "scale",
    "sub",
    "z_axis",
]

jit = njit(cache=True, nogil=True)
inlined = njit(cache=True, nogil=True, inline="always")
"""A kernel compiled into each caller (numba's own inlining): no call, so none of the reference counts that a
call between compiled functions takes of each array and structure it passes (tens of ns per call)."""


@jit
def cross(a, b):
    """a x b."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@jit
def dot(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@jit
def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@jit
def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@jit
def scale(s, a):
    return (s * a[0], s * a[1], s * a[2])


@jit
def matvec(M, a):
    """M a for a 3x3 array M."""
    return (
        M[0, 0] * a[0] + M[0, 1] * a[1] + M[0, 2] * a[2],
        M[1, 0] * a[0] + M[1, 1] * a[1] + M[1, 2] * a[2],
        M[2, 0] * a[0] + M[2, 1] * a[1] + M[2, 2] * a[2],
    )


@jit
def at(a, b: int):
    """Row b of an (n, 3) array as a 3-tuple."""
    return (a[b, 0], a[b, 1], a[b, 2])


@jit
def put(a, b: int, v) -> None:
    """a[b] = v for an (n, 3) array and a 3-vector v."""
    a[b, 0], a[b, 1], a[b, 2] = v[0], v[1], v[2]


@jit
def matvec_at(M, b: int, a):
    """M[b] a for an (n, 3, 3) array M."""
    return (
        M[b, 0, 0] * a[0] + M[b, 0, 1] * a[1] + M[b, 0, 2] * a[2],
        M[b, 1, 0] * a[0] + M[b, 1, 1] * a[1] + M[b, 1, 2] * a[2],
        M[b, 2, 0] * a[0] + M[b, 2, 1] * a[1] + M[b, 2, 2] * a[2],
    )


@jit
def z_axis(R, b: int):
    """The third column of R[b]: body b's z axis, its joint axis z_b (Table 1)."""
    return (R[b, 0, 2], R[b, 1, 2], R[b, 2, 2])


@jit
def copy_into(dst: np.ndarray, src: np.ndarray) -> None:
    """dst[i] = src[i] for a vector src, element by element: the array assignment ``dst[:] = src`` makes numba
    compile its broadcasting and its error messages, seconds of a cold start."""
    for i in range(src.shape[0]):
        dst[i] = src[i]


@jit
def matvec_n(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """A x for a matrix A and a vector x, as a loop: numba's ``@`` calls BLAS through scipy, and importing
    scipy.linalg costs every process a fifth of a second at its first compiled call."""
    y = np.empty(A.shape[0])
    for i in range(A.shape[0]):
        s = 0.0
        for j in range(A.shape[1]):
            s += A[i, j] * x[j]
        y[i] = s
    return y


@jit
def rot_mul_T(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A B^T for 3 x 3 arrays (see :func:`matvec_n`)."""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[j, 0] + A[i, 1] * B[j, 1] + A[i, 2] * B[j, 2]
    return out


@jit
def quat_to_rot(x: float, y: float, z: float, w: float) -> np.ndarray:
    """Rotation matrix of the quaternion [x, y, z, w] (normalised here)."""
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array(
        [
            [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
            [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
            [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)],
        ]
    )


@jit
def rotation_vector(E: np.ndarray):
    """The rotation vector (axis times angle, angle in [0, pi]) of a rotation matrix E: the log map, with the
    axis taken from the diagonal of (E + I) / 2 near pi, where the skew part vanishes."""
    c = max(-1.0, min(1.0, 0.5 * (E[0, 0] + E[1, 1] + E[2, 2] - 1.0)))
    angle = math.acos(c)
    ax, ay, az = E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]
    s = math.sqrt(ax * ax + ay * ay + az * az)  # 2 sin(angle)
    if angle < 1e-6:
        return (0.5 * ax, 0.5 * ay, 0.5 * az)
    if math.pi - angle > 1e-4:
        k = angle / s
        return (k * ax, k * ay, k * az)
    # near pi: B = (E + I) / 2 = u u^T; take the largest column, its sign from the skew part
    d = (0.5 * (E[0, 0] + 1.0), 0.5 * (E[1, 1] + 1.0), 0.5 * (E[2, 2] + 1.0))
    i = 0 if d[0] >= d[1] and d[0] >= d[2] else (1 if d[1] >= d[2] else 2)
    ui = math.sqrt(max(d[i], 0.0))
    u = [0.0, 0.0, 0.0]
    for j in range(3):
        u[j] = ui if j == i else 0.25 * (E[i, j] + E[j, i]) / ui
    skew = (ax, ay, az)
    sign = 1.0 if u[0] * skew[0] + u[1] * skew[1] + u[2] * skew[2] >= 0.0 else -1.0
    return (sign * angle * u[0], sign * angle * u[1], sign * angle * u[2])


def rot_to_quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion [x, y, z, w] of a rotation matrix (w >= 0)."""
    tr = np.trace(R)
    if tr > 0.0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, 0.25 * s]
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q = [0.0, 0.0, 0.0, (R[k, j] - R[j, k]) / s]
        q[i] = 0.25 * s
        q[j] = (R[j, i] + R[i, j]) / s
        q[k] = (R[k, i] + R[i, k]) / s
    out = np.array(q)
    return out if out[3] >= 0.0 else -out
