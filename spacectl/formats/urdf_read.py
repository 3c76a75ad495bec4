"""URDF files read into the neutral tree (:class:`~spacectl.formats.file_tree.FileTree`), every problem located.

Read with :mod:`spacectl.files.xmlio` (the standard library's expat; why not urdfdom is said there). What is
read: each ``<link>``'s ``<inertial>`` (``<origin xyz rpy>``: the CoM and the orientation of the inertia's
axes in the link frame; the inertia is rotated into the link frame, I = R I' R^T), each ``<joint>``'s type,
``<parent>``, ``<child>``, ``<origin>``, ``<axis>`` (default 1 0 0, as the URDF specification says) and
``<mimic>``. Visual and collision geometry, meshes, materials, ``<limit>``, ``<dynamics>``,
``<transmission>`` and ``<gazebo>`` are ignored: only the rigid-body dynamics is taken.

Refused, each as one located problem: a root element other than ``<robot>``, a link or joint without a
name or named twice, an unknown joint type, a joint whose parent or child link does not exist, a link with
two parents or a closed loop, several root links, a mass that is negative or not a number, a zero mass with
a non-zero inertia (a zero mass with a zero inertia is a massless frame). Whether an inertia is a rigid
body's is checked on the bodies the links make once fixed joints are merged (:mod:`.tree_import`): files
found in the wild carry point masses and slightly indefinite inertias on links fixed to others.

Leniencies (warned once per file, :class:`~spacectl.formats.file_tree.RobotFileWarning`): a revolute or
prismatic joint without ``<limit>`` (urdfdom refuses it), an ``<inertia>`` missing its off-diagonal
products (read as zero).
"""

from __future__ import annotations

import math
import os

import numpy as np

from ..files.errors import Problem, SpacectlFileError
from ..files.xmlio import Element, load_xml
from ..model.description import Inertial, rot_rpy
from .file_tree import FILE_JOINT_TYPES, FileJoint, FileLink, FileTree, warn_leniency

__all__ = ["URDF_JOINT_TYPES", "inertia_problem", "read_urdf", "urdf_tree"]

URDF_JOINT_TYPES = tuple(t for t in FILE_JOINT_TYPES if t != "ball")
_DIAGONAL = ("ixx", "iyy", "izz")
_PRODUCTS = ("ixy", "ixz", "iyz")


def read_urdf(path: str | os.PathLike[str]) -> FileTree:
    """The URDF file at ``path`` as a tree; :class:`SpacectlFileError` with every problem found."""
    return urdf_tree(load_xml(path), os.fspath(path))


class _Reader:
    """Collects the problems of one file and the leniencies to warn about (the first of each kind)."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.problems: list[Problem] = []
        self.lenient: dict[str, tuple[Problem, int]] = {}

    def problem(self, element: Element, field: str, message: str) -> None:
        self.problems.append(Problem(self.path, element.line, element.column, field, message))

    def leniency(self, kind: str, element: Element, field: str, message: str) -> None:
        first, count = self.lenient.get(kind, (Problem(self.path, element.line, element.column, field, message), 0))
        self.lenient[kind] = (first, count + 1)

    def warn(self) -> None:
        for first, count in self.lenient.values():
            more = f" (and {count - 1} more like it in this file)" if count > 1 else ""
            warn_leniency(Problem(first.path, first.line, first.column, first.field, first.message + more))

    def numbers(self, element: Element, attribute: str, field: str, n: int, default: str | None) -> np.ndarray:
        """The ``n`` numbers of an attribute (``default`` if it is absent; None: required)."""
        text = element.get(attribute, default)
        if text is None:
            self.problem(element, field, f"missing attribute {attribute!r}")
            return np.zeros(n)
        try:
            values = [float(part) for part in text.split()]
        except ValueError:
            values = []
        if len(values) != n or not all(math.isfinite(v) for v in values):
            what = "a finite number" if n == 1 else f"{n} finite numbers separated by spaces"
            self.problem(element, field, f"must be {what} (got {text.strip()[:40]!r})")
            return np.zeros(n)
        return np.array(values)

    def origin(self, element: Element | None, field: str) -> np.ndarray:
        """The pose of an ``<origin xyz rpy>`` element (identity if absent)."""
        T = np.eye(4)
        if element is not None:
            T[:3, 3] = self.numbers(element, "xyz", f"{field}.origin.xyz", 3, "0 0 0")
            T[:3, :3] = rot_rpy(*self.numbers(element, "rpy", f"{field}.origin.rpy", 3, "0 0 0"))
        return T


def inertia_problem(inertia: np.ndarray) -> str | None:
    """Why a rotational inertia cannot be a rigid body's (None if it can): positive definite, and the
    principal moments obey the triangle inequality, as the robot file's schema requires."""
    eig = np.linalg.eigvalsh(inertia)
    if not eig[0] > 0.0:
        return f"the inertia is not positive definite (principal moments {eig.round(9).tolist()})"
    a, b, c = eig
    if a + b < c * (1.0 - 1e-9):
        return f"the principal moments {eig.round(9).tolist()} violate the triangle inequality (no rigid body has them)"
    return None


def _inertial(reader: _Reader, link: Element, field: str) -> Inertial | None:
    element = link.find("inertial")
    if element is None:
        return None
    field = f"{field}.inertial"
    pose = reader.origin(element.find("origin"), field)
    mass_element = element.find("mass")
    if mass_element is None:
        reader.problem(element, field, "an <inertial> needs a <mass value=...>")
        return None
    (mass,) = reader.numbers(mass_element, "value", f"{field}.mass.value", 1, None)
    inertia_element = element.find("inertia")
    if inertia_element is None:
        reader.problem(element, field, "an <inertial> needs an <inertia ixx=... iyy=... izz=...>")
        return None
    ifield = f"{field}.inertia"
    values = {k: reader.numbers(inertia_element, k, f"{ifield}.{k}", 1, None)[0] for k in _DIAGONAL}
    missing = [k for k in _PRODUCTS if inertia_element.get(k) is None]
    if missing:
        message = f"no {', '.join(missing)}: read as 0 (urdfdom requires all six)"
        reader.leniency("products", inertia_element, ifield, message)
    values |= {k: reader.numbers(inertia_element, k, f"{ifield}.{k}", 1, "0")[0] for k in _PRODUCTS}
    I = np.array(
        [
            [values["ixx"], values["ixy"], values["ixz"]],
            [values["ixy"], values["iyy"], values["iyz"]],
            [values["ixz"], values["iyz"], values["izz"]],
        ]
    )
    if mass < 0.0:
        reader.problem(mass_element, f"{field}.mass.value", f"a mass must not be negative (got {mass!r})")
        return None
    if mass == 0.0:
        if np.any(I != 0.0):
            reader.problem(inertia_element, ifield, "a zero mass with a non-zero inertia: no rigid body has it")
        return None
    R = pose[:3, :3]
    return Inertial(mass, pose[:3, 3], R @ I @ R.T)


def _joint(reader: _Reader, element: Element, links: dict[str, FileLink]) -> FileJoint | None:
    name = element.get("name")
    field = f"joint[{name}]"
    kind = element.get("type")
    ok = True
    if kind not in URDF_JOINT_TYPES:
        got = "no type" if kind is None else f"got {kind!r}"
        reader.problem(element, f"{field}.type", f"unknown joint type ({got}; one of {', '.join(URDF_JOINT_TYPES)})")
        ok = False
    ends: dict[str, str] = {}
    for end in ("parent", "child"):
        end_element = element.find(end)
        link = None if end_element is None else end_element.get("link")
        if end_element is None or link is None:
            reader.problem(element, f"{field}.{end}", f"missing <{end} link=...>")
            ok = False
        elif link not in links:
            reader.problem(end_element, f"{field}.{end}.link", f"no link named {link!r} in the file")
            ok = False
        else:
            ends[end] = link
    origin = reader.origin(element.find("origin"), field)
    axis = np.array([1.0, 0.0, 0.0])
    axis_element = element.find("axis")
    if axis_element is not None:
        axis = reader.numbers(axis_element, "xyz", f"{field}.axis.xyz", 3, "1 0 0")
        norm = float(np.linalg.norm(axis))
        if kind in ("revolute", "continuous", "prismatic", "planar") and not norm > 1e-12:
            reader.problem(axis_element, f"{field}.axis.xyz", "the joint axis must not be the zero vector")
            ok = False
        elif norm > 0.0:
            axis = axis / norm
    if kind in ("revolute", "prismatic") and element.find("limit") is None:
        message = f"a {kind} joint without <limit> (urdfdom refuses it): read as unlimited, limits are not used"
        reader.leniency("limit", element, f"{field}.limit", message)
    if not ok or name is None:
        return None
    mimic = element.find("mimic") is not None
    return FileJoint(name, kind, ends["parent"], ends["child"], origin, axis, element.line, mimic, element.column)  # type: ignore[arg-type]


def _structure(reader: _Reader, tree: FileTree, joints: dict[str, Element]) -> None:
    """A tree: one parent per link, one root, no loop."""
    seen: dict[str, FileJoint] = {}
    for joint in tree.joints:
        element = joints[joint.name]
        if joint.child == joint.parent:
            reader.problem(element, f"joint[{joint.name}].child", "a joint's child is its own parent (a loop)")
        elif joint.child in seen:
            other = seen[joint.child]
            message = (
                f"link {joint.child!r} already has a parent joint, {other.name!r} (line {other.line}): a link has one"
                " parent, closed loops are not supported"
            )
            reader.problem(element, f"joint[{joint.name}].child", message)
        else:
            seen[joint.child] = joint
    if reader.problems:
        return
    roots = tree.roots
    if not roots:
        first = tree.joints[0]
        reader.problem(joints[first.name], f"joint[{first.name}]", "no root link: the joints form a closed loop")
        return
    if len(roots) > 1:
        for name in roots[1:]:
            link = tree.links[name]
            message = (
                f"a second root link: no joint has it as its child, as {roots[0]!r} (line"
                f" {tree.links[roots[0]].line}); a robot has one root, connect it with a joint"
            )
            reader.problems.append(Problem(reader.path, link.line, link.column, f"link[{name}]", message))
        return
    reached = {roots[0]}
    stack = [roots[0]]
    while stack:
        for joint in tree.child_joints(stack.pop()):
            if joint.child not in reached:
                reached.add(joint.child)
                stack.append(joint.child)
    for joint in tree.joints:  # links on a loop have parents but hang from no root
        if joint.child not in reached:
            message = "this joint closes a loop (its links hang from no root): closed loops are not supported"
            reader.problem(joints[joint.name], f"joint[{joint.name}]", message)
            return


def urdf_tree(root: Element, path: str) -> FileTree:
    """The tree of a parsed URDF document (``path`` names the file in problems)."""
    reader = _Reader(path)
    if root.tag != "robot":
        reader.problem(root, "<root>", f"a URDF file's root element is <robot>, not <{root.tag}>")
        raise SpacectlFileError(reader.problems)
    links: dict[str, FileLink] = {}
    for element in root.findall("link"):
        name = element.get("name")
        if not name:
            reader.problem(element, "link", "a link needs a name")
        elif name in links:
            reader.problem(
                element, f"link[{name}]", f"a second link named {name!r} (the first: line {links[name].line})"
            )
        else:
            links[name] = FileLink(name, _inertial(reader, element, f"link[{name}]"), element.line, element.column)
    joints: dict[str, Element] = {}
    read: list[FileJoint] = []
    for element in root.findall("joint"):
        name = element.get("name")
        if not name:
            reader.problem(element, "joint", "a joint needs a name")
            continue
        if name in joints:
            message = f"a second joint named {name!r} (the first: line {joints[name].line})"
            reader.problem(element, f"joint[{name}]", message)
            continue
        joints[name] = element
        joint = _joint(reader, element, links)
        if joint is not None:
            read.append(joint)
    if not links and not reader.problems:
        reader.problem(root, "robot", "a robot needs at least one <link>")
    if reader.problems:
        raise SpacectlFileError(reader.problems)
    tree = FileTree(path, "urdf", links, tuple(read))
    _structure(reader, tree, joints)
    if reader.problems:
        raise SpacectlFileError(reader.problems)
    reader.warn()
    return tree
