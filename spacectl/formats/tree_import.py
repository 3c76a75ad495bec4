"""A robot file's tree (:class:`~spacectl.formats.file_tree.FileTree`, from a URDF or an MJCF file) turned
into the model's :class:`~spacectl.model.description.RobotDescription`, every problem located in the file.

* The base: the child of a ``floating`` joint (an MJCF free joint) hanging from a massless root, a planar
  base from a ``planar`` joint about z or a chain prismatic x, prismatic y, revolute z (MJCF slide, slide,
  hinge) from a massless root through massless links, or else the root link itself (a fixed-base arm
  becomes a free-flying one).
* Bodies: a link and every link fixed to it (``fixed`` joints, and the joints named in ``lock``, at zero)
  are one rigid body, combined exactly (:func:`spacectl.model.payload.combine`), in the frame of the link
  that a moving joint moves (or of the base link).
* spacectl's base frame sits at the base body's CoM: it is the base link's frame shifted to the CoM (its
  orientation kept), and every arm's mount is expressed in it.
* Arms: each moving joint (revolute, continuous, prismatic) leaving the base body starts an arm, named
  after that joint (:func:`arm_name`); its links, parents first (depth first, children in file order), are
  the bodies below, named by their joints (DOF names are joint names, :func:`dof_name`). Continuous joints
  are revolute joints.
* Tips: one per leaf body of an arm, at the one massless frame fixed to it that has nothing fixed below it
  (UR5's ``tool0``, the Panda's ``panda_hand_tcp``; ``tool0`` if there are several, the ROS-Industrial
  tool flange), else at the leaf's own frame. An arm with one tip names it after the arm; several are
  named after their frames' links.

Refused, located: a moving body without mass, an inertia of a moving body or of the base that is not a
rigid body's (after combining), a mimic joint (unless locked), a floating, planar or ball joint below the
base, a joint named in ``lock`` that the file does not have.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..files.errors import Problem, SpacectlFileError
from ..model.coordinates import PLANAR_BASE, SPATIAL_BASE, configuration_names
from ..model.description import ArmDescription, Inertial, LinkDescription, RobotDescription, TipDescription
from ..model.payload import RigidBody, combine
from .file_tree import MOVING_JOINT_TYPES, FileJoint, FileTree, warn_leniency
from .urdf_read import inertia_problem

__all__ = ["FileArms", "arm_name", "arms_from_tree", "base_frame", "description_from_tree", "dof_name"]

_TOOL_FRAME = "tool0"
_BASE_NAMES = frozenset(
    {*PLANAR_BASE, *SPATIAL_BASE, *configuration_names(PLANAR_BASE, 3), *configuration_names(SPATIAL_BASE, 7)}
)
_NAME_START = re.compile(r"^[A-Za-z_]")
_ROBOT_NAME = re.compile(r"[^A-Za-z0-9_.-]")


def dof_name(name: str) -> str:
    """A file's joint name as a DOF name: characters other than letters, digits, ``_`` and ``-`` become
    ``_``, and ``j_`` goes before a name that does not start with a letter or ``_``."""
    out = re.sub(r"[^A-Za-z0-9_-]", "_", name)
    return out if _NAME_START.match(out) else f"j_{out}"


def arm_name(name: str) -> str:
    """A joint's name as an arm name (letters, digits and ``_``, starting with a letter): other characters
    become ``_``, and ``arm_`` goes before a name that does not start with a letter."""
    out = re.sub(r"[^A-Za-z0-9_]", "_", name)
    return out if out[:1].isalpha() else f"arm_{out}"


@dataclass(frozen=True)
class FileArms:
    """The arms of a file hanging from its root body (mounts in the root link's frame), and that body (None:
    massless), for arms composed onto another base."""

    arms: tuple[ArmDescription, ...]
    root: RigidBody | None


@dataclass
class _Body:
    """A rigid body of the converted tree: the link whose frame it uses, the joint that moves it (None: the
    base), its member links with each one's pose in the body's frame."""

    link: str
    joint: FileJoint | None
    members: dict[str, np.ndarray]
    inertial: RigidBody | None = None


def _translation(p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


class _Converter:
    def __init__(self, tree: FileTree, lock: Iterable[str]) -> None:
        self.tree = tree
        self.lock = tuple(lock)
        self.problems: list[Problem] = []
        names = {joint.name for joint in tree.joints}
        for name in self.lock:
            if name not in names:
                moving = [j.name for j in tree.joints if j.type in MOVING_JOINT_TYPES]
                message = f"no joint named {name!r} in {tree.path} (its moving joints: {', '.join(moving) or 'none'})"
                self.problems.append(Problem(tree.path, 1, 1, "lock", message))
        self.locked = set(self.lock)
        self.dofs: dict[str, FileJoint] = {}
        self.lenient: list[str] = []

    def rigid(self, joint: FileJoint) -> bool:
        """Whether a joint holds its child fixed to its parent (fixed, or locked at zero)."""
        return joint.type == "fixed" or joint.name in self.locked

    # -- bodies -------------------------------------------------------------------------------------
    def body(self, link: str, joint: FileJoint | None) -> tuple[_Body, list[FileJoint]]:
        """The body whose frame is ``link``'s, and the moving joints that leave it, in depth-first file order."""
        members = {link: np.eye(4)}
        leaving: list[FileJoint] = []
        stack = [link]
        while stack:
            parent = stack.pop()
            for child in self.tree.child_joints(parent):
                if self.rigid(child):
                    members[child.child] = members[parent] @ child.origin
                    stack.append(child.child)
                else:
                    leaving.append(child)
        body = _Body(link, joint, members)
        body.inertial = self.combined(body)
        return body, leaving

    def combined(self, body: _Body) -> RigidBody | None:
        """The members' inertials in the body's frame, combined (None if they are all massless)."""
        total: RigidBody | None = None
        for name, T in body.members.items():
            inertial = self.tree.links[name].inertial
            if inertial is None or inertial.mass == 0.0:
                continue
            part = RigidBody(inertial.mass, inertial.com, inertial.inertia).moved(T[:3, :3], T[:3, 3])
            total = part if total is None else combine(total, part)
        if total is None:
            return None
        return RigidBody(total.mass, total.com, (total.inertia + total.inertia.T) / 2.0)  # R I R^T rounds unevenly

    def check_body(self, body: _Body, what: str) -> None:
        """A moving body (or the base) has mass and an inertia a rigid body can have."""
        tree, joint = self.tree, body.joint
        fixed = [name for name in body.members if name != body.link]
        also = f" (nor do the links fixed to it: {', '.join(fixed)})" if fixed else ""
        if body.inertial is None:
            if joint is not None:
                message = (
                    f"link {body.link!r}, which this joint moves, has no mass{also}: a moving body needs a mass"
                    f" and an inertia (give it an <inertial>, or lock the joint: --lock {joint.name})"
                )
                self.problems.append(tree.joint_problem(joint, message))
            else:
                self.problems.append(tree.link_problem(body.link, f"the base link has no mass{also}"))
            return
        problem = inertia_problem(body.inertial.inertia)
        if problem:
            if fixed:
                problem += f" (combined with the links fixed to it: {', '.join(fixed)})"
            message = problem if joint is not None else f"{what}: {problem}"
            self.problems.append(tree.link_problem(body.link, message, f"{tree.link_field(body.link)}.inertial"))
            return
        for name in body.members:
            inertial = tree.links[name].inertial
            if inertial is not None and name != body.link and inertia_problem(inertial.inertia):
                self.lenient.append(name)

    # -- the base -----------------------------------------------------------------------------------
    def base_link(self) -> tuple[str, str]:
        """The base link and the base's kind."""
        tree = self.tree
        root = tree.roots[0]
        joints = [j for j in tree.child_joints(root) if not self.rigid(j)]
        massless = tree.links[root].inertial is None
        if massless and len(joints) == 1 and len(tree.child_joints(root)) == 1:
            joint = joints[0]
            if joint.type == "floating":
                return joint.child, "spatial"
            if joint.type == "planar":
                if not np.allclose(joint.axis, [0.0, 0.0, 1.0]) or not np.allclose(joint.origin[:3, :3], np.eye(3)):
                    message = "a planar base moves in the x-y plane of the root link: its joint's axis is 0 0 1"
                    self.problems.append(tree.joint_problem(joint, message, f"joint[{joint.name}].axis"))
                return joint.child, "planar"
            planar = self.planar_chain(joint)
            if planar is not None:
                return planar, "planar"
        return root, "spatial"

    def planar_chain(self, first: FileJoint) -> str | None:
        """The base link of a chain prismatic x, prismatic y, revolute z through massless links (the planar
        base spacectl's URDF export writes, an MJCF slide-slide-hinge root), None if ``first`` starts none."""
        tree, joint = self.tree, first
        for axis, kinds in (((1.0, 0.0, 0.0), ("prismatic",)), ((0.0, 1.0, 0.0), ("prismatic",))):
            if joint.type not in kinds or not np.allclose(joint.axis, axis) or tree.links[joint.child].inertial:
                return None
            following = tree.child_joints(joint.child)
            if len(following) != 1 or not np.allclose(joint.origin[:3, :3], np.eye(3)):
                return None
            joint = following[0]
        yaw = joint.type in ("revolute", "continuous") and np.allclose(joint.axis, [0.0, 0.0, 1.0])
        return joint.child if yaw and np.allclose(joint.origin[:3, :3], np.eye(3)) else None

    # -- arms ---------------------------------------------------------------------------------------
    def arm(self, first: FileJoint, parent_members: dict[str, np.ndarray], mount_frame: np.ndarray) -> ArmDescription:
        """The arm that ``first`` starts (its parent link in the base body's members; ``mount_frame``: the
        base body's frame in spacectl's base frame)."""
        links: list[LinkDescription] = []
        bodies: list[_Body] = []
        leaves: list[int] = []
        mount = mount_frame @ parent_members[first.parent]
        stack: list[tuple[FileJoint, int, dict[str, np.ndarray]]] = [(first, -1, parent_members)]
        while stack:
            joint, parent, members = stack.pop()
            self.check_joint(joint)
            body, leaving = self.body(joint.child, joint)
            if body.inertial is not None or len(leaving) != 1 or len(body.members) != 1:
                # a massless link carrying one more joint and nothing else is a joint frame (an MJCF body with
                # several joints): the mass after it moves with both joints
                self.check_body(body, "a moving link's inertia")
            index = len(links)
            placement = joint.origin if parent == -1 else members[joint.parent] @ joint.origin
            inertial = body.inertial or RigidBody(0.0, np.zeros(3), np.zeros((3, 3)))
            kind = "prismatic" if joint.type == "prismatic" else "revolute"
            links.append(
                LinkDescription(
                    placement,
                    Inertial(inertial.mass, inertial.com, inertial.inertia),
                    kind,
                    joint.axis if np.linalg.norm(joint.axis) > 0 else np.array([1.0, 0.0, 0.0]),
                    parent=parent,
                    name=dof_name(joint.name),
                )
            )
            bodies.append(body)
            if not leaving:
                leaves.append(index)
            stack.extend((child, index, body.members) for child in reversed(leaving))
        name = arm_name(first.name)
        tips = [self.tip(bodies[i], i) for i in leaves]
        if len(tips) == 1:
            tips = [TipDescription(name, tips[0].link, tips[0].pose)]
        return ArmDescription(name, mount, tuple(links), tuple(tips))

    def check_joint(self, joint: FileJoint) -> None:
        tree = self.tree
        name = dof_name(joint.name)
        if name in _BASE_NAMES:
            message = f"a joint may not be named like a base coordinate ({name}): rename it in the file"
            self.problems.append(tree.joint_problem(joint, message, f"joint[{joint.name}].name"))
        elif name in self.dofs:
            other = self.dofs[name]
            message = f"joint names {other.name!r} (line {other.line}) and {joint.name!r} both become the DOF {name!r}"
            self.problems.append(tree.joint_problem(joint, message, f"joint[{joint.name}].name"))
        self.dofs.setdefault(name, joint)
        if joint.type not in MOVING_JOINT_TYPES:
            message = f"a {joint.type} joint below the base is not supported (only the base may move freely)"
            self.problems.append(tree.joint_problem(joint, message, f"joint[{joint.name}].type"))
        elif joint.mimic:
            message = f"mimic joints are not supported; lock it with --lock {joint.name} or remove the mimic"
            self.problems.append(tree.joint_problem(joint, message, f"joint[{joint.name}].mimic"))

    def tip(self, body: _Body, index: int) -> TipDescription:
        """The tip of a leaf body: its one massless end frame, else ``tool0`` among several, else its own frame."""
        tree = self.tree
        fixed_below = {self.tree.parent_joint(name).parent for name in body.members if name != body.link}  # type: ignore[union-attr]
        frames = [
            name
            for name in body.members
            if name != body.link and tree.links[name].inertial is None and name not in fixed_below
        ]
        if len(frames) != 1:
            frames = [name for name in frames if name == _TOOL_FRAME]
        frame = frames[0] if len(frames) == 1 else body.link
        return TipDescription(dof_name(frame), index, body.members[frame])

    # -- the whole ----------------------------------------------------------------------------------
    def raise_problems(self) -> None:
        if self.problems:
            raise SpacectlFileError(self.problems)

    def base_and_arms(self) -> tuple[str, _Body, tuple[ArmDescription, ...], np.ndarray]:
        """(kind, base body, arms, offset of the base CoM in the base link's frame)."""
        self.raise_problems()
        link, kind = self.base_link()
        base, leaving = self.body(link, None)
        self.check_body(base, "the base's inertia")
        com = np.zeros(3) if base.inertial is None else np.asarray(base.inertial.com, float)
        arms = tuple(self.arm(joint, base.members, _translation(-com)) for joint in leaving)
        self.raise_problems()
        self.warn()
        return kind, base, arms, com

    def warn(self) -> None:
        if self.lenient:
            first = self.lenient[0]
            more = f" (and {len(self.lenient) - 1} more like it)" if len(self.lenient) > 1 else ""
            message = (
                f"{inertia_problem(self.tree.links[first].inertial.inertia)}: accepted, since the link is fixed to"  # type: ignore[union-attr]
                f" a body whose combined inertia is a rigid body's{more}"
            )
            warn_leniency(self.tree.link_problem(first, message, f"{self.tree.link_field(first)}.inertial"))


def _unique_arm_names(arms: tuple[ArmDescription, ...]) -> tuple[ArmDescription, ...]:
    """Arms whose names collide after :func:`arm_name` get ``_2``, ``_3``, ... (their tips follow); a tip
    named like another arm gets ``_tip``."""
    arms = _renamed_arms(arms)
    names = {arm.name for arm in arms}
    out = []
    for arm in arms:
        tips = tuple(
            TipDescription(f"{t.name}_tip", t.link, t.pose) if t.name in names and t.name != arm.name else t
            for t in arm.tips
        )
        out.append(ArmDescription(arm.name, arm.mount, arm.links, tips))
    return tuple(out)


def _renamed_arms(arms: tuple[ArmDescription, ...]) -> tuple[ArmDescription, ...]:
    seen: dict[str, int] = {}
    out = []
    for arm in arms:
        count = seen.get(arm.name, 0) + 1
        seen[arm.name] = count
        if count == 1:
            out.append(arm)
            continue
        name = f"{arm.name}_{count}"
        tips = tuple(TipDescription(name if t.name == arm.name else t.name, t.link, t.pose) for t in arm.tips)
        out.append(ArmDescription(name, arm.mount, arm.links, tips))
    return tuple(out)


def _robot_name(tree: FileTree) -> str:
    """The robot's name: the file's stem, made a plain folder name."""
    from pathlib import Path

    name = _ROBOT_NAME.sub("_", Path(tree.path).stem) or "robot"
    return name if name[:1].isalnum() else f"robot_{name}"


def description_from_tree(tree: FileTree, *, lock: Iterable[str] = ()) -> RobotDescription:
    """The robot of a file's tree (see the module docstring); :class:`SpacectlFileError` with every problem,
    located in the file."""
    converter = _Converter(tree, lock)
    kind, base, arms, _ = converter.base_and_arms()
    if not arms:
        message = "no moving joint leaves the base: a robot needs at least one arm"
        raise SpacectlFileError([tree.link_problem(base.link, message)])
    inertial = base.inertial
    assert inertial is not None  # checked: the base has mass
    base_inertial = Inertial(inertial.mass, np.zeros(3), inertial.inertia)
    return RobotDescription(_robot_name(tree), kind, base_inertial, _unique_arm_names(arms))  # type: ignore[arg-type]


def base_frame(tree: FileTree, *, lock: Iterable[str] = ()) -> tuple[str, np.ndarray]:
    """The file's base link and the pose (4 x 4) of spacectl's base frame in that link's frame: a translation
    to the base body's CoM (what turns Pinocchio's free-flyer coordinates into spacectl's, docs/robots-urdf.md)."""
    converter = _Converter(tree, lock)
    _, base, _, com = converter.base_and_arms()
    return base.link, _translation(com)


def arms_from_tree(tree: FileTree, *, lock: Iterable[str] = ()) -> FileArms:
    """The arms of a file's tree hanging from its root body, mounts in the root link's frame, and that body,
    for arms composed onto another base (a floating or planar root joint is refused: the root is fixed to
    the other base)."""
    converter = _Converter(tree, lock)
    converter.raise_problems()
    root = tree.roots[0]
    body, leaving = converter.body(root, None)
    for joint in leaving:
        if joint.type in ("floating", "planar", "ball"):
            message = (
                f"arms composed onto a base hang from the file's root link, fixed: a {joint.type} joint is refused"
            )
            converter.problems.append(tree.joint_problem(joint, message, f"joint[{joint.name}].type"))
    converter.raise_problems()
    arms = tuple(converter.arm(joint, body.members, np.eye(4)) for joint in leaving)
    converter.raise_problems()
    converter.warn()
    if not arms:
        raise SpacectlFileError([tree.link_problem(root, "no moving joint leaves the root link: the file has no arm")])
    return FileArms(_unique_arm_names(arms), body.inertial)
