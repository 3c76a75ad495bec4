"""Read an MJCF file (MuJoCo's format) into the neutral tree of :mod:`spacectl.formats.file_tree`.

Why MuJoCo's own compiler (``mujoco.MjModel.from_xml_path``) rather than parsing the XML by hand: what a body
weighs and where its joints are is rarely written in the file. Defaults and their classes (``childclass``,
nested ``<default>``), ``<include>``, ``<frame>``, ``angle="degree"``, ``eulerseq``, ``axisangle``,
``xyaxes`` and ``zaxis`` orientations, and above all the inertias MuJoCo infers from geoms
(``inertiafromgeom``: the mass and inertia of spheres, capsules, boxes, meshes at their density, summed per
body), are the compiler's rules, changed between releases; reimplementing them would give a robot that only
looks like the one MuJoCo simulates. The compiled model (``body_parentid``, ``body_pos``/``body_quat``,
``body_ipos``/``body_iquat``, ``body_mass``, ``body_inertia``, ``jnt_type``/``jnt_pos``/``jnt_axis``/
``jnt_bodyid``, names) is therefore read, and the XML (:mod:`spacectl.files.xmlio`, with lines) only to
locate problems: a compiled body or joint is matched to its element by order in the document (by name
when the counts differ, as after ``<replicate>``). MuJoCo is the optional extra ``spacectl[mjcf]``.

Mapping (``docs/robots.md``, MJCF section):

* the body with a free joint (a child of the world) is the base: a ``floating`` joint from ``world``; a
  root body whose joints are a slide along world x, a slide along world y (either order) then a hinge about
  world z is a planar base (one ``planar`` joint about z at the hinge's anchor); a single world child
  without joints is the root link itself; otherwise ``world`` is the root (a fixed-base model, whose arms
  :func:`~spacectl.formats.tree_import.arms_from_tree` can mount on a base of one's own);
* a hinge is ``revolute``, a slide ``prismatic``, about the compiled axis in the body frame; a body without
  joints is ``fixed`` to its parent; joint values are measured from MuJoCo's ``qpos0`` (a joint's ``ref``);
* several joints in one body: MuJoCo turns the body about each joint's axis through its anchor (``pos``),
  in order, so the body's pose is ``B Tr(p1) J1(q1) Tr(-p1) Tr(p2) J2(q2) Tr(-p2) ...`` (B: the body's pose
  in its parent); joints 1 to n-1 move massless links ``<body>:<joint>``, link k placed ``Tr(p_k -
  p_{k-1})`` from the previous one (``B Tr(p_1)`` for the first), and joint n the body's own link, placed
  likewise: that link's frame is at the anchor p_n, the body's frame at ``Tr(-p_n)`` in it (its inertial and
  its children's placements moved by that), so the body's inertia is on the last joint's link;
* static bodies welded to the world (a floor, a target) are left out, named in one warning; unnamed
  bodies are named ``body<id>`` (MuJoCo's body id), unnamed joints ``<body>_<k>`` (k from 1 in the body),
  each said in one warning; what MuJoCo simulates and
  spacectl's model has not (armature, damping, friction loss, springs, limits, actuator gears, tendons,
  gravity, a medium's density and viscosity) is listed in one warning.

Refused, each with the file and line of its element: a ball joint, several free bodies, a moving body that
the base does not carry, an ``<equality>`` constraint, a planar root that is not slide x, slide y, hinge z,
and everything MuJoCo itself refuses (a free joint below the top level, a moving body without mass or
inertia, a missing mesh file, ...), its message passed on at the element it names.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..files.errors import Problem, SpacectlFileError
from ..files.xmlio import Element, load_xml
from ..model.description import Inertial
from .file_tree import FileJoint, FileJointType, FileLink, FileTree, warn_leniency

__all__ = ["MJCF_NEEDS_MUJOCO", "read_mjcf"]

MJCF_NEEDS_MUJOCO = "reading MJCF needs MuJoCo: pip install 'spacectl[mjcf]'"
WORLD = "world"
_ROOT = "<root>"
_FREE, _BALL, _SLIDE, _HINGE = 0, 1, 2, 3
_TYPES = {_SLIDE: "prismatic", _HINGE: "revolute"}
_AXIS_TOL = 1e-12


def read_mjcf(path: str | os.PathLike[str]) -> FileTree:
    """The robot of the MJCF file at ``path`` as a :class:`FileTree` (see the module docstring); a
    :class:`SpacectlFileError` with located problems if the file cannot be read, MuJoCo refuses it, or it
    holds what spacectl does not support."""
    shown = os.fspath(path)
    document = _Document.load(shown)
    try:
        import mujoco
    except ImportError:
        raise SpacectlFileError([Problem(shown, 1, 1, _ROOT, MJCF_NEEDS_MUJOCO)]) from None
    try:
        model = mujoco.MjModel.from_xml_path(shown)
    except ValueError as exc:
        raise SpacectlFileError([document.mujoco_problem(str(exc))]) from None
    return _Reader(model, document).tree()


# --- where the compiled model's bodies and joints are written ----------------------------------------------


@dataclass
class _Placed:
    """An element, the file it is written in and, for an included one, the main file's ``<include>``."""

    element: Element
    path: str
    via: Element | None = None


@dataclass
class _Document:
    """The MJCF file's elements with their lines, ``<include>`` expanded: the bodies under ``<worldbody>`` in
    document order (MuJoCo's body order), each body's joints, the ``<equality>`` constraints."""

    path: str
    root: Element
    bodies: list[_Placed] = field(default_factory=list)
    equalities: list[_Placed] = field(default_factory=list)
    everything: list[_Placed] = field(default_factory=list)

    @classmethod
    def load(cls, path: str) -> _Document:
        document = cls(path, load_xml(path))
        document._walk(document.root, path, None, in_world=False, depth=0)
        return document

    def _walk(self, element: Element, path: str, via: Element | None, *, in_world: bool, depth: int) -> None:
        for child in element.children:
            if child.tag == "include" and child.get("file") and depth < 20:
                self.everything.append(_Placed(child, path, via))
                included = os.path.join(os.path.dirname(self.path), child.get("file") or "")
                if os.path.isfile(included):  # else MuJoCo says so, located at this element
                    self._walk(load_xml(included), included, via or child, in_world=in_world, depth=depth + 1)
                continue
            placed = _Placed(child, path, via)
            self.everything.append(placed)
            if in_world and child.tag == "body":
                self.bodies.append(placed)
            if element.tag == "equality":
                self.equalities.append(placed)
            self._walk(child, path, via, in_world=in_world or child.tag == "worldbody", depth=depth)

    def body(self, index: int, name: str, nbody: int) -> _Placed:
        """The element of compiled body ``index`` (>= 1) named ``name``."""
        if len(self.bodies) == nbody - 1:
            return self.bodies[index - 1]
        return self.named(name, ("body",)) or _Placed(self.root, self.path)

    def named(self, name: str, tags: tuple[str, ...] | None = None) -> _Placed | None:
        """The first element named ``name`` (of one of ``tags``), if any."""
        if not name:
            return None
        return next(
            (p for p in self.everything if p.element.get("name") == name and (tags is None or p.element.tag in tags)),
            None,
        )

    def problem(self, placed: _Placed, what: str, message: str) -> Problem:
        element = placed.element
        return Problem(placed.path, element.line, element.column, what, message)

    @staticmethod
    def at(placed: _Placed) -> tuple[int, int]:
        """The element's (line, column) in the main file: its own, or that of the ``<include>`` that brought it
        in (a tree has one file)."""
        element = placed.via or placed.element
        return element.line, element.column

    def mujoco_problem(self, text: str) -> Problem:
        """MuJoCo's compiler error as a located problem: at the element it names (``Element name 'a', id 2,
        line 4``, ``Element 'include', line 3``: by name, else by its line and tag), at the element that names
        the file it could not open, else at the top of the file."""
        lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
        first = re.sub(r"^(XML )?Error:\s*", "", lines[0]) if lines else "MuJoCo could not load the file"
        message = f"MuJoCo refuses the model: {first}"
        where = re.search(r"Element (?:name '([^']*)', id \d+|'([^']*)'), line (\d+)", text)
        candidates: list[_Placed] = []
        if where:
            name, tag, line = where.group(1), where.group(2), int(where.group(3))
            named = [p for p in self.everything if name and p.element.get("name") == name]
            on_line = [p for p in self.everything if p.path == self.path and p.element.line == line]
            mentioned = [p for p in on_line if p.element.tag == tag or p.element.tag in first.split()]
            candidates = [p for p in named if p.element.line == line] or named or mentioned or on_line[-1:]
            if not candidates:
                return Problem(self.path, line, 1, _ROOT, message)
        opened = re.search(r"[Ff]ile '([^']+)'", first)
        if opened and not candidates:
            wanted = Path(opened.group(1)).name
            candidates = [p for p in self.everything if Path(p.element.get("file") or "").name == wanted]
        if not candidates:
            return Problem(self.path, 1, 1, _ROOT, message)
        element = candidates[0].element
        label = element.get("name") or element.get("file") or ""
        return self.problem(candidates[0], f"{element.tag}[{label}]" if label else element.tag, message)


# --- the compiled model as a tree ---------------------------------------------------------------------------


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    """The rotation of a unit quaternion (w, x, y, z), MuJoCo's order."""
    w, x, y, z = (float(v) for v in q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _pose(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def _translation(p: np.ndarray) -> np.ndarray:
    return _pose(np.eye(3), p)


class _Reader:
    """One compiled MjModel read into a FileTree, with its document for locations."""

    def __init__(self, model: Any, document: _Document) -> None:
        self.m = model
        self.doc = document
        self.nbody = int(model.nbody)
        self.parent = [int(p) for p in model.body_parentid]
        self.links: dict[str, FileLink] = {}
        self.frame: dict[int, np.ndarray] = {}  # body -> its MuJoCo frame in its link's frame, where they differ
        self.joints: list[FileJoint] = []
        self.problems: list[Problem] = []
        self.unnamed: list[str] = []
        self.unnamed_bodies: list[str] = []
        self.body_names = self._body_names()
        self.joint_names = self._joint_names()
        self.taken = set(self.body_names) | set(self.joint_names) | {WORLD}

    # names and places

    def _body_names(self) -> list[str]:
        names = [WORLD]
        used = {self.m.body(b).name for b in range(self.nbody)}
        for b in range(1, self.nbody):
            name = self.m.body(b).name
            if not name:
                name = self._fresh(f"body{b}", used)
                used.add(name)
                self.unnamed_bodies.append(name)
            names.append(name)
        return names

    def _joint_names(self) -> list[str]:
        names: list[str] = []
        used = {self.m.joint(j).name for j in range(self.m.njnt)}
        for j in range(self.m.njnt):
            name = self.m.joint(j).name
            if not name:
                b = int(self.m.jnt_bodyid[j])
                name = self._fresh(f"{self.body_names[b]}_{j - int(self.m.body_jntadr[b]) + 1}", used)
                used.add(name)
                self.unnamed.append(name)
            names.append(name)
        return names

    @staticmethod
    def _fresh(name: str, used: set[str]) -> str:
        fresh, k = name, 1
        while fresh in used:
            k += 1
            fresh = f"{name}_{k}"
        return fresh

    def _name(self, wanted: str) -> str:
        name = self._fresh(wanted, self.taken)
        self.taken.add(name)
        return name

    def body_place(self, b: int) -> _Placed:
        return self.doc.body(b, self.m.body(b).name, self.nbody)

    def joint_place(self, j: int) -> _Placed:
        b = int(self.m.jnt_bodyid[j])
        body = self.body_place(b)
        elements = [c for c in body.element.children if c.tag in ("joint", "freejoint")]
        k = j - int(self.m.body_jntadr[b])
        if len(elements) == int(self.m.body_jntnum[b]):
            return _Placed(elements[k], body.path)
        return self.doc.named(self.m.joint(j).name, ("joint", "freejoint")) or body

    def refuse(self, placed: _Placed, what: str, message: str) -> None:
        self.problems.append(self.doc.problem(placed, what, message))

    def body_joints(self, b: int) -> list[int]:
        start = int(self.m.body_jntadr[b])
        return list(range(start, start + int(self.m.body_jntnum[b]))) if start >= 0 else []

    def body_pose(self, b: int) -> np.ndarray:
        return _pose(_quat_matrix(self.m.body_quat[b]), np.array(self.m.body_pos[b], dtype=float))

    def inertial(self, b: int) -> Inertial:
        R = _quat_matrix(self.m.body_iquat[b])
        inertia = R @ np.diag(np.array(self.m.body_inertia[b], dtype=float)) @ R.T
        return Inertial(
            float(self.m.body_mass[b]), np.array(self.m.body_ipos[b], dtype=float), (inertia + inertia.T) / 2
        )

    def subtree(self, b: int) -> Iterator[int]:
        yield b
        for c in range(b + 1, self.nbody):
            if self.parent[c] == b:
                yield from self.subtree(c)

    def moves(self, b: int) -> bool:
        return any(self.m.body_jntnum[c] > 0 for c in self.subtree(b))

    # the tree

    def tree(self) -> FileTree:
        children = [b for b in range(1, self.nbody) if self.parent[b] == 0]
        static = [b for b in children if not self.moves(b)]
        moving = [b for b in children if self.moves(b)]
        if not moving:
            where = self.body_place(children[0]) if children else _Placed(self.doc.root, self.doc.path)
            raise SpacectlFileError([self.doc.problem(where, "worldbody", "no body moves: the file has no robot")])
        self.check_joints(moving)
        self.check_equalities()
        if self.problems:
            raise SpacectlFileError(self.problems)
        free = [b for b in moving if any(self.m.jnt_type[j] == _FREE for j in self.body_joints(b))]
        if free:
            self.root_joint(free[0])
        elif len(moving) == 1 and (planar := self.planar(moving[0])) is not None:
            self.planar_root(moving[0], *planar)
        elif len(moving) == 1 and not self.body_joints(moving[0]):
            self.links[self.body_names[moving[0]]] = self.link(moving[0])
        else:
            self.links[WORLD] = FileLink(WORLD, None, *self.doc.at(self.body_place(moving[0])))
            for b in moving:
                self.body(b)
        for root in free or moving:
            for b in self.subtree(root):
                if b != root:
                    self.body(b)
        if self.problems:
            raise SpacectlFileError(self.problems)
        self.warn_once(static)
        return FileTree(self.doc.path, "mjcf", self.links, tuple(self.joints))

    def check_joints(self, moving: list[int]) -> None:
        """Ball joints, several free bodies, a moving body the free base does not carry: refused."""
        free: list[int] = []
        for root in moving:
            for b in self.subtree(root):
                for j in self.body_joints(b):
                    kind = int(self.m.jnt_type[j])
                    if kind == _BALL:
                        self.refuse(
                            self.joint_place(j),
                            f"joint[{self.joint_names[j]}]",
                            "a ball joint is not supported (spacectl's joints turn about one axis or slide along "
                            "one): replace it by three hinges about independent axes",
                        )
                    elif kind == _FREE:
                        free.append(j)
                        if len(self.body_joints(b)) > 1:
                            self.refuse(
                                self.joint_place(j),
                                f"joint[{self.joint_names[j]}]",
                                f"body {self.body_names[b]!r} has a free joint and other joints: the free joint "
                                "alone makes it the base",
                            )
        if len(free) > 1:
            bodies = ", ".join(repr(self.body_names[int(self.m.jnt_bodyid[j])]) for j in free)
            for j in free[1:]:
                self.refuse(
                    self.joint_place(j),
                    f"joint[{self.joint_names[j]}]",
                    f"several free bodies ({bodies}): a robot has one base; weld the others to it or remove them",
                )
        elif free and len(moving) > 1:
            base = self.body_names[int(self.m.jnt_bodyid[free[0]])]
            for b in moving:
                if b != int(self.m.jnt_bodyid[free[0]]):
                    self.refuse(
                        self.body_place(b),
                        f"body[{self.body_names[b]}]",
                        f"this body moves but is not carried by the base {base!r} (the body with the free joint): "
                        "a second robot or a loose object is not supported; remove it",
                    )

    def check_equalities(self) -> None:
        if not self.m.neq:
            return
        for placed in self.doc.equalities or [_Placed(self.doc.root, self.doc.path)]:
            tag = placed.element.tag
            self.refuse(
                placed,
                f"equality.{tag}",
                f"an <equality> constraint ({tag}: a closed loop or a coupling of joints) is not supported; "
                "remove it and the joints become independent DOFs",
            )

    def planar(self, b: int) -> tuple[int, int, int] | None:
        """The (slide x, slide y, hinge z) joints of a planar root body, or None if its joints are not three;
        refused (recorded) if they are three but not a planar base."""
        joints = self.body_joints(b)
        kinds = sorted(int(self.m.jnt_type[j]) for j in joints)
        if kinds != [_SLIDE, _SLIDE, _HINGE]:
            return None
        R = _quat_matrix(self.m.body_quat[b])
        world = {j: R @ np.array(self.m.jnt_axis[j], dtype=float) for j in joints}
        slides = [j for j in joints if self.m.jnt_type[j] == _SLIDE]
        hinge = next(j for j in joints if self.m.jnt_type[j] == _HINGE)

        def along(j: int, k: int) -> bool:
            return bool(np.allclose(world[j], np.eye(3)[k], rtol=0.0, atol=_AXIS_TOL))

        x = next((j for j in slides if along(j, 0)), None)
        y = next((j for j in slides if along(j, 1)), None)
        if x is None or y is None or not along(hinge, 2) or joints[-1] != hinge:
            self.refuse(
                self.joint_place(joints[0]),
                f"body[{self.body_names[b]}]",
                "a root body with two slides and a hinge is a planar base only as a slide along world x, a "
                "slide along world y (either order) and then a hinge about world z",
            )
            raise SpacectlFileError(self.problems)
        return x, y, hinge

    # links and joints

    def link(self, b: int, X: np.ndarray | None = None) -> FileLink:
        """Body ``b`` as a link whose frame has the body's frame at ``X`` (None: the body's frame itself)."""
        if X is not None:
            self.frame[b] = X
        inertial = self.inertial(b)
        if X is not None:
            R, t = X[:3, :3], X[:3, 3]
            inertia = R @ inertial.inertia @ R.T
            inertial = Inertial(inertial.mass, R @ inertial.com + t, (inertia + inertia.T) / 2)
        return FileLink(self.body_names[b], inertial, *self.doc.at(self.body_place(b)))

    def placement(self, b: int) -> np.ndarray:
        """Body ``b``'s pose in its parent's link frame at ``qpos0``."""
        X = self.frame.get(self.parent[b])
        return self.body_pose(b) if X is None else X @ self.body_pose(b)

    def massless(self, name: str, at: tuple[int, int]) -> str:
        name = self._name(name)
        self.links[name] = FileLink(name, None, *at)
        return name

    def add_joint(
        self, name: str, kind: FileJointType, parent: str, child: str, origin: np.ndarray, axis, at: tuple[int, int]
    ) -> None:
        line, column = at
        axis = np.array(axis, dtype=float)
        self.joints.append(FileJoint(name, kind, parent, child, origin, axis, line, column=column))

    def root_joint(self, b: int) -> None:
        """The free base: a floating joint from the world at the body's pose."""
        self.links[WORLD] = FileLink(WORLD, None, *self.doc.at(self.body_place(b)))
        self.links[self.body_names[b]] = self.link(b)
        j = self.body_joints(b)[0]
        at = self.doc.at(self.joint_place(j))
        self.add_joint(self.joint_names[j], "floating", WORLD, self.body_names[b], self.body_pose(b), [0, 0, 1], at)

    def planar_root(self, b: int, x: int, y: int, hinge: int) -> None:
        """The planar base: world pose Tr(A) Planar(x, y, yaw) [R_B, -R_B p_h], A = P_B + R_B p_h (p_h: the
        hinge's anchor; the slides move the body along world x and y before it turns). The base link's frame
        is world-aligned at the anchor, the body's frame at [R_B, -R_B p_h] in it."""
        R_B, P_B = _quat_matrix(self.m.body_quat[b]), np.array(self.m.body_pos[b], dtype=float)
        p_h = np.array(self.m.jnt_pos[hinge], dtype=float)
        name, at = self.body_names[b], self.doc.at(self.joint_place(hinge))
        self.links[WORLD] = FileLink(WORLD, None, *at)
        offset = np.array_equal(R_B, np.eye(3)) and not p_h.any()
        self.links[name] = self.link(b, None if offset else _pose(R_B, -R_B @ p_h))
        self.add_joint(self.joint_names[hinge], "planar", WORLD, name, _translation(P_B + R_B @ p_h), [0, 0, 1], at)

    def body(self, b: int) -> None:
        """Body ``b`` and the joints that move it from its parent (see the module docstring): its link's frame
        is at its last joint's anchor p_n, the body's frame at Tr(-p_n) in it."""
        name = self.body_names[b]
        parent = self.body_names[self.parent[b]]
        joints = self.body_joints(b)
        last = np.array(self.m.jnt_pos[joints[-1]], dtype=float) if joints else np.zeros(3)
        link = self.link(b, _translation(-last) if last.any() else None)
        self.links[name] = link
        if not joints:
            at = (link.line, link.column)
            self.add_joint(self._name(f"{name}_weld"), "fixed", parent, name, self.placement(b), [0, 0, 1], at)
            return
        previous, origin, anchor = parent, self.placement(b), np.zeros(3)
        for k, j in enumerate(joints):
            p = np.array(self.m.jnt_pos[j], dtype=float)
            origin = origin @ _translation(p - anchor)
            at = self.doc.at(self.joint_place(j))
            child = name if k == len(joints) - 1 else self.massless(f"{name}:{self.joint_names[j]}", at)
            kind = _TYPES[int(self.m.jnt_type[j])]
            self.add_joint(self.joint_names[j], kind, previous, child, origin, self.m.jnt_axis[j], at)
            previous, origin, anchor = child, np.eye(4), p

    # what is left out

    def warn(self, placed: _Placed, what: str, message: str) -> None:
        warn_leniency(self.doc.problem(placed, what, message))

    def warn_once(self, static: list[int]) -> None:
        """One located warning per kind of thing left out or renamed."""
        m = self.m
        if static:
            shown = ", ".join(self.body_names[b] for b in static)
            self.warn(
                self.body_place(static[0]),
                f"body[{self.body_names[static[0]]}]",
                f"static bodies welded to the world are not part of the robot, left out: {shown}",
            )
        if self.unnamed_bodies:
            b = self.body_names.index(self.unnamed_bodies[0])
            self.warn(
                self.body_place(b),
                "body",
                f"unnamed bodies named body<id> (MuJoCo's body id): {', '.join(self.unnamed_bodies)}",
            )
        if self.unnamed:
            j = self.joint_names.index(self.unnamed[0])
            self.warn(
                self.joint_place(j),
                "joint",
                f"unnamed joints named <body>_<k> (k from 1 in the body): {', '.join(self.unnamed)}",
            )
        moving = [j for j in range(m.njnt) if m.jnt_type[j] in (_SLIDE, _HINGE)]
        refs = [j for j in moving if m.qpos0[m.jnt_qposadr[j]] != 0.0]
        if refs:
            shown = ", ".join(self.joint_names[j] for j in refs)
            self.warn(
                self.joint_place(refs[0]),
                f"joint[{self.joint_names[refs[0]]}].ref",
                f"joint values are measured from each joint's ref (MuJoCo's qpos0): {shown}",
            )
        ignored = []
        for label, values in (
            ("armature", m.dof_armature),
            ("damping", m.dof_damping),
            ("frictionloss", m.dof_frictionloss),
            ("stiffness and springref", m.jnt_stiffness),
        ):
            if count := int(np.count_nonzero(np.asarray(values))):
                ignored.append(f"joint {label} ({count})")
        if count := int(np.count_nonzero(m.jnt_limited)):
            ignored.append(f"joint limits ({count})")
        if m.nu:
            ignored.append(f"actuators and their gear ({m.nu}; spacectl's inputs are the joint forces)")
        if m.ntendon:
            ignored.append(f"tendons ({m.ntendon})")
        if math.hypot(*m.opt.gravity) > 0.0:
            ignored.append("gravity")
        if m.opt.density or m.opt.viscosity:
            ignored.append("the medium's density and viscosity")
        if ignored:
            where = _Placed(self.doc.root, self.doc.path)
            self.warn(where, "mujoco", f"not in spacectl's model, left out: {', '.join(ignored)}")
