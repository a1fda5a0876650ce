"""Robot descriptions: URDF text from a parameter, a ``.urdf`` or ``.xacro`` file, or a pybullet_data name. ROS-free.

    description = load_description("franka_panda/panda.urdf")          # a pybullet_data name
    description = load_description("/abs/robot.xacro", {"prefix": "a_"})  # xacro with arguments
    description = RobotDescription.from_text(rospy.get_param("robot_description"), "robot_description")
    description.joints["panda_joint1"].upper                             # limits, damping, friction

What a Gazebo user's description needs before pybullet can load it:

* xacro is expanded by PyPI's ``xacro`` (ROS's xacro as a plain package); ``$(find pkg)`` needs the package on
  ROS_PACKAGE_PATH, as it does under roslaunch;
* ``package://pkg/...`` and relative mesh file names become absolute paths (pybullet knows no packages);
* joint limits, damping and friction are read here from the URDF, so that :mod:`tf_node.sim.robot` can apply
  them the way Gazebo does (pybullet itself ignores ``<dynamics>``).

A malformed file or a missing xacro argument raises :class:`DescriptionError` naming the file and, where the
parser says it, the line.
"""
from __future__ import annotations

import math
import os
import re
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass, field
from typing import Dict, List, Mapping, Optional

import pybullet_data

MOVABLE_TYPES = ("revolute", "continuous", "prismatic")
"""URDF joint types a controller can claim (fixed, floating and planar joints have no single coordinate)."""


class DescriptionError(ValueError):
    """A robot description that cannot be read; the message names the file (or parameter) and the line."""


@dataclass
class JointSpec:
    """One URDF joint, as the controllers and the robot need it."""

    name: str
    type: str
    """URDF type: revolute, continuous, prismatic, fixed, floating or planar."""
    parent: str
    child: str
    lower: float = -math.inf
    """Position limit (rad or m); -inf for a continuous joint or one without limits."""
    upper: float = math.inf
    effort: float = math.inf
    """Effort limit (N m or N) from ``<limit effort>``; inf when not given."""
    velocity: float = math.inf
    """Velocity limit (rad/s or m/s) from ``<limit velocity>``; inf when not given."""
    damping: float = 0.0
    """Viscous damping (N m s / rad) from ``<dynamics damping>``."""
    friction: float = 0.0
    """Coulomb friction (N m) from ``<dynamics friction>``."""
    mimic: Optional[str] = None
    """The joint this one mimics (``<mimic joint>``), if any: its position follows
    ``mimic_multiplier * master + mimic_offset`` (URDF's defaults 1 and 0)."""
    mimic_multiplier: float = 1.0
    mimic_offset: float = 0.0
    origin_xyz: tuple = (0.0, 0.0, 0.0)
    """``<origin xyz>``: the child frame in the parent link's frame at zero joint position, m."""
    origin_rpy: tuple = (0.0, 0.0, 0.0)
    """``<origin rpy>``, fixed-axis roll, pitch, yaw, rad."""
    axis: tuple = (1.0, 0.0, 0.0)
    """``<axis xyz>`` in the joint frame (URDF's default: x)."""

    @property
    def movable(self) -> bool:
        return self.type in MOVABLE_TYPES

    @property
    def bounded(self) -> bool:
        """Has a finite position range (revolute and prismatic joints with lower < upper)."""
        return self.type != "continuous" and math.isfinite(self.lower) and math.isfinite(self.upper) \
            and self.lower < self.upper


@dataclass
class RobotDescription:
    """A URDF ready for pybullet: its text (meshes absolute), where it came from, and its joints and links."""

    urdf: str
    """URDF text with every mesh file name absolute."""
    source: str
    """Where it came from, for messages: a file path or a parameter name."""
    name: str = ""
    """The ``<robot name>``."""
    joints: Dict[str, JointSpec] = field(default_factory=dict)
    """Every joint by name, in file order."""
    links: List[str] = field(default_factory=list)
    """Every link name, in file order."""
    root_link: str = ""
    """The link that is no joint's child (the base)."""
    frame_links: List[str] = field(default_factory=list)
    """Links without an ``<inertial>``: frames only (an IMU mount, a base_footprint). Gazebo lumps them into
    their parent; pybullet would give each 1 kg and a unit inertia (:meth:`Robot.load` makes them light)."""

    @property
    def movable_joints(self) -> List[str]:
        """Names of the joints a controller can claim, in file order."""
        return [name for name, joint in self.joints.items() if joint.movable]

    @classmethod
    def from_text(cls, text: str, source: str, base_dir: str = "") -> "RobotDescription":
        """Parse URDF text (``source`` names it in errors; relative meshes resolve against ``base_dir``)."""
        if not isinstance(text, str) or not text.strip():
            raise DescriptionError(f"{source}: empty robot description")
        try:
            root = ElementTree.fromstring(text)
        except ElementTree.ParseError as exc:
            line, column = exc.position
            raise DescriptionError(f"{source}:{line}:{column}: malformed XML: {exc}") from None
        if root.tag != "robot":
            raise DescriptionError(f"{source}: the root element is <{root.tag}>, not <robot> (is it an SDF or a "
                                   "xacro that was not expanded?)")
        for mesh in root.iter("mesh"):
            name = mesh.get("filename", "")
            if name:
                mesh.set("filename", resolve_resource(name, base_dir, source))
        _check_origins(root, source)
        description = cls(ElementTree.tostring(root, encoding="unicode"), source, root.get("name", ""))
        description.links = [link.get("name", "") for link in root.findall("link")]
        description.frame_links = [link.get("name", "") for link in root.findall("link")
                                   if link.find("inertial") is None]
        children = set()
        for element in root.findall("joint"):
            joint = _joint_spec(element, source)
            if joint.name in description.joints:
                raise DescriptionError(f"{source}: joint {joint.name!r} is defined twice")
            description.joints[joint.name] = joint
            children.add(joint.child)
        for joint in description.joints.values():
            master = description.joints.get(joint.mimic) if joint.mimic else None
            if joint.mimic and (master is None or not master.movable or master.mimic):
                reason = "no such joint" if master is None else "a fixed joint" if not master.movable else \
                    f"itself a mimic of {master.mimic!r}"
                raise DescriptionError(f"{source}: joint {joint.name!r} mimics {joint.mimic!r}: {reason}")
        roots = [link for link in description.links if link not in children]
        if not description.links:
            raise DescriptionError(f"{source}: the robot has no <link>")
        if len(roots) != 1:
            raise DescriptionError(f"{source}: expected one root link, found {roots or 'none'}")
        description.root_link = roots[0]
        return description

    def with_overrides(self, overrides: Mapping, where: str = "urdf_overrides") -> "RobotDescription":
        """This description with corrections of its URDF applied to the text, for a URDF one cannot edit (a
        pybullet_data model, a vendor's package); a Gazebo user would edit the file instead::

            links:  {base_link: {inertial_origin: [-0.00065, -0.00085, 0.09947], mass: 33.455}}
            joints: {front_left_wheel: {effort: 100.0, velocity: 20.0}}

        ``inertial_origin`` moves a link's centre of mass (its ``<inertial><origin xyz>``), ``mass`` sets its
        ``<mass value>``; ``effort`` and ``velocity`` set a joint's ``<limit>``. An unknown link, joint or key, or
        a value that is not a finite number, raises DescriptionError naming ``where`` and the key."""
        if not overrides:
            return self
        if not isinstance(overrides, Mapping):
            raise DescriptionError(f"{where}: expected a mapping with links: and joints:, got {overrides!r}")
        unknown = sorted(set(overrides) - {"links", "joints"})
        if unknown:
            raise DescriptionError(f"{where}: unknown key(s) {unknown} (known: links, joints)")
        root = ElementTree.fromstring(self.urdf)
        for kind, keys in (("link", ("inertial_origin", "mass")), ("joint", ("effort", "velocity"))):
            entries = overrides.get(kind + "s") or {}
            if not isinstance(entries, Mapping):
                raise DescriptionError(f"{where}/{kind}s: expected a mapping of {kind} names, got {entries!r}")
            for name, values in entries.items():
                element = root.find(f"./{kind}[@name='{name}']")
                if element is None:
                    raise DescriptionError(f"{where}/{kind}s/{name}: {self.source} has no {kind} {name!r}")
                if not isinstance(values, Mapping) or set(values) - set(keys):
                    raise DescriptionError(f"{where}/{kind}s/{name}: expected a mapping of {', '.join(keys)}, "
                                           f"got {values!r}")
                for key, value in values.items():
                    _apply_override(element, kind, key, value, f"{where}/{kind}s/{name}/{key}", self.source)
        text = ElementTree.tostring(root, encoding="unicode")
        return RobotDescription.from_text(text, f"{self.source} (with {where})")


def _finite_numbers(value, count: int, where: str) -> List[float]:
    values = value if isinstance(value, (list, tuple)) else [value]
    try:
        numbers = [float(v) for v in values]
    except (TypeError, ValueError):
        numbers = []
    if len(numbers) != count or not all(math.isfinite(v) for v in numbers) or isinstance(value, bool):
        raise DescriptionError(f"{where}: expected {count} finite number{'s' if count > 1 else ''}, got {value!r}")
    return numbers


def _apply_override(element, kind: str, key: str, value, where: str, source: str) -> None:
    """One override of :meth:`RobotDescription.with_overrides` on its ``<link>`` or ``<joint>`` element."""
    if kind == "link":
        inertial = element.find("inertial")
        if inertial is None:
            raise DescriptionError(f"{where}: link {element.get('name')!r} of {source} has no <inertial> to correct")
        if key == "inertial_origin":
            origin = inertial.find("origin")
            if origin is None:
                origin = ElementTree.SubElement(inertial, "origin")
            origin.set("xyz", " ".join(repr(v) for v in _finite_numbers(value, 3, where)))
        else:
            mass = inertial.find("mass")
            if mass is None:
                mass = ElementTree.SubElement(inertial, "mass")
            (number,) = _finite_numbers(value, 1, where)
            if number <= 0:
                raise DescriptionError(f"{where}: must be > 0, got {value!r}")
            mass.set("value", repr(number))
        return
    (number,) = _finite_numbers(value, 1, where)
    if number <= 0:
        raise DescriptionError(f"{where}: must be > 0, got {value!r}")
    limit = element.find("limit")
    if limit is None:
        limit = ElementTree.SubElement(element, "limit")
    limit.set(key, repr(number))


def _check_origins(root, source: str) -> None:
    """Every ``<origin>`` of a joint or link holds three numbers in ``xyz`` and ``rpy``: urdfdom, which
    robot_state_publisher and rviz read the description with, refuses the whole robot otherwise, while
    pybullet would load it silently (an unexpanded ``$(arg x)``, a typo)."""
    for kind in ("joint", "link"):
        for element in root.findall(kind):
            for origin in element.iter("origin"):
                for attribute in ("xyz", "rpy"):
                    text = origin.get(attribute)
                    if text is None:
                        continue
                    parts = text.split()
                    try:
                        ok = len(parts) == 3 and all(math.isfinite(float(p)) for p in parts)
                    except ValueError:
                        ok = False
                    if not ok:
                        raise DescriptionError(f"{source}: {kind} {element.get('name', '')!r}: origin "
                                               f"{attribute}={text!r} is not three numbers (an unexpanded "
                                               "xacro substitution? load the file through xacro)")


def _number(element, attribute: str, default: float, source: str, where: str) -> float:
    text = element.get(attribute) if element is not None else None
    if text is None or text.strip() == "":
        return default
    try:
        value = float(text)
    except ValueError:
        raise DescriptionError(f"{source}: {where}: {attribute}={text!r} is not a number") from None
    if math.isnan(value):
        raise DescriptionError(f"{source}: {where}: {attribute} is NaN")
    return value


def _joint_spec(element, source: str) -> JointSpec:
    name = element.get("name", "")
    where = f"joint {name!r}"
    kind = element.get("type", "")
    if kind not in MOVABLE_TYPES + ("fixed", "floating", "planar"):
        raise DescriptionError(f"{source}: {where}: unknown type {kind!r}")
    parent, child = element.find("parent"), element.find("child")
    if parent is None or child is None:
        raise DescriptionError(f"{source}: {where}: needs <parent link> and <child link>")
    joint = JointSpec(name, kind, parent.get("link", ""), child.get("link", ""))
    limit = element.find("limit")
    if kind in ("revolute", "prismatic") and limit is None:
        raise DescriptionError(f"{source}: {where}: a {kind} joint needs a <limit> (URDF spec)")
    if limit is not None:
        joint.effort = _number(limit, "effort", math.inf, source, where)
        joint.velocity = _number(limit, "velocity", math.inf, source, where)
        if kind != "continuous":
            joint.lower = _number(limit, "lower", 0.0, source, where)
            joint.upper = _number(limit, "upper", 0.0, source, where)
    dynamics = element.find("dynamics")
    joint.damping = _number(dynamics, "damping", 0.0, source, where)
    joint.friction = _number(dynamics, "friction", 0.0, source, where)
    mimic = element.find("mimic")
    if mimic is not None:
        joint.mimic = mimic.get("joint") or None
        if joint.mimic is None:
            raise DescriptionError(f"{source}: {where}: <mimic> needs a joint attribute")
        joint.mimic_multiplier = _number(mimic, "multiplier", 1.0, source, f"{where} <mimic>")
        joint.mimic_offset = _number(mimic, "offset", 0.0, source, f"{where} <mimic>")
    origin, axis = element.find("origin"), element.find("axis")
    if origin is not None:  # _check_origins has made sure they are three numbers
        joint.origin_xyz = tuple(float(v) for v in origin.get("xyz", "0 0 0").split())
        joint.origin_rpy = tuple(float(v) for v in origin.get("rpy", "0 0 0").split())
    if axis is not None:
        try:
            values = tuple(float(v) for v in axis.get("xyz", "1 0 0").split())
        except ValueError:
            values = ()
        if len(values) != 3:
            raise DescriptionError(f"{source}: {where}: axis xyz={axis.get('xyz')!r} is not three numbers")
        if any(values):
            joint.axis = values
        elif joint.movable:  # a fixed joint's axis is unused (pybullet_data's panda has 0 0 0 there)
            raise DescriptionError(f"{source}: {where}: axis xyz={axis.get('xyz')!r} is not a direction")
    for key in ("effort", "velocity", "damping", "friction"):
        if getattr(joint, key) < 0:
            raise DescriptionError(f"{source}: {where}: {key} must be >= 0, got {getattr(joint, key)}")
    return joint


_PACKAGE_URL = re.compile(r"^package://([^/]+)/(.*)$")


def package_path(package: str) -> Optional[str]:
    """Folder of a ROS package found on ROS_PACKAGE_PATH (what rospack does, without needing rospack)."""
    try:
        import rospkg  # Debian's python3-rospkg, with ROS; not needed for files without package:// URLs
        return rospkg.RosPack().get_path(package)
    except Exception:  # not installed, or the package is unknown to it: look on the path ourselves
        pass
    for top in filter(None, os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep)):
        for folder, dirs, files in os.walk(top):
            if "package.xml" in files:
                dirs[:] = []
                if _package_name(os.path.join(folder, "package.xml")) == package:
                    return folder
    return None


def _package_name(manifest: str) -> str:
    try:
        element = ElementTree.parse(manifest).getroot().find("name")
        return element.text.strip() if element is not None and element.text else ""
    except (OSError, ElementTree.ParseError):
        return ""


def resolve_resource(name: str, base_dir: str, source: str) -> str:
    """An absolute path for a mesh ``filename``: ``package://pkg/x`` (the package on ROS_PACKAGE_PATH, else, as
    pybullet reads it, ``pkg/x`` beside the URDF), ``file:///x``, absolute, or relative to ``base_dir``. A package
    that cannot be found either way is an error naming it."""
    match = _PACKAGE_URL.match(name)
    if match:
        folder = package_path(match.group(1))
        if folder is None and base_dir:
            # pybullet's own reading of package://: the path after it, beside the URDF (pybullet_data's
            # panda.urdf names its meshes package://meshes/...)
            beside = os.path.join(base_dir, match.group(1), match.group(2))
            if os.path.exists(beside):
                return beside
        if folder is None:
            raise DescriptionError(f"{source}: mesh {name!r}: package {match.group(1)!r} is not on "
                                   "ROS_PACKAGE_PATH")
        return os.path.join(folder, match.group(2))
    if name.startswith("file://"):
        return name[len("file://"):]
    if "://" in name or os.path.isabs(name) or not base_dir:
        return name
    return os.path.join(base_dir, name)


def find_description_file(path: str) -> str:
    """An absolute file for ``path``: absolute, relative to the working folder, or a pybullet_data name."""
    candidates = [path] if os.path.isabs(path) else [os.path.abspath(path),
                                                     os.path.join(pybullet_data.getDataPath(), path)]
    for candidate in candidates:
        if os.path.isfile(candidate):
            return candidate
    raise DescriptionError(f"robot description {path!r} not found (looked in {', '.join(candidates)})")


def expand_xacro(path: str, arguments: Optional[Mapping[str, str]] = None) -> str:
    """The URDF text of a xacro file with ``arguments`` (``name:=value``). Errors name the file and line."""
    try:
        import xacro
    except ImportError:  # requirements.txt installs it; a user's own venv might not
        raise DescriptionError(f"{path}: xacro is not installed (pip install xacro)") from None
    mappings = {str(k): str(v) for k, v in (arguments or {}).items()}
    try:
        document = xacro.process_file(path, mappings=mappings)
    except xacro.XacroException as exc:
        raise DescriptionError(f"{path}: xacro: {exc}{_xacro_location(exc)}") from None
    except ElementTree.ParseError as exc:  # not raised by xacro's minidom, kept for safety
        raise DescriptionError(f"{path}: malformed XML: {exc}") from None
    except Exception as exc:  # xml.parsers.expat.ExpatError: "mismatched tag: line 7, column 2"
        raise DescriptionError(f"{path}: {type(exc).__name__}: {exc}") from None
    return document.toprettyxml(indent="  ")


def _xacro_location(exc) -> str:
    macro = getattr(exc, "macro", None)
    return f" (in macro {macro})" if macro else ""


def urdf_for_parameter(description: RobotDescription) -> str:
    """The URDF text for a ``robot_description`` parameter: meshes as ``file://`` URLs, which rviz and
    robot_state_publisher read (a bare absolute path is not a URL to them); ``from_text`` reads it back."""
    root = ElementTree.fromstring(description.urdf)
    for mesh in root.iter("mesh"):
        name = mesh.get("filename", "")
        if os.path.isabs(name):
            mesh.set("filename", "file://" + name)
    return ElementTree.tostring(root, encoding="unicode")


def main(argv=None) -> int:
    """``scripts/robot_description FILE [name:=value ...]``: the URDF text of a .urdf, a .xacro (with its
    arguments) or a pybullet_data name, for ``<param name="robot_description" command="...">``. A bad file
    prints the error naming it (and the line) and exits 2, which roslaunch reports."""
    import sys
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help"):
        print("usage: robot_description FILE [name:=value ...]  (a .urdf, a .xacro or a pybullet_data name)",
              file=sys.stderr if not args else sys.stdout)
        return 0 if args else 2
    mappings = {}
    for arg in args[1:]:
        name, sep, value = arg.partition(":=")
        if not sep or not name:
            print(f"robot_description: argument {arg!r} is not name:=value", file=sys.stderr)
            return 2
        mappings[name] = value
    try:
        description = load_description(args[0], mappings)
    except DescriptionError as exc:
        print(f"robot_description: {exc}", file=sys.stderr)
        return 2
    sys.stdout.write(urdf_for_parameter(description))
    return 0


def load_description(spec: str, arguments: Optional[Mapping[str, str]] = None) -> RobotDescription:
    """A description from URDF text (it starts with ``<``), a ``.urdf`` / ``.xacro`` path, or a pybullet_data
    name; ``arguments`` are the xacro arguments."""
    if spec.lstrip().startswith("<"):
        return RobotDescription.from_text(spec, "robot_description")
    path = find_description_file(spec)
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except (OSError, UnicodeDecodeError) as exc:
        raise DescriptionError(f"{path}: cannot read: {exc}") from None
    # A .urdf can still hold xacro's substitutions: pybullet_data's husky.urdf has $(optenv HUSKY_IMU_XYZ ...)
    # in an origin, which pybullet skips and robot_state_publisher cannot parse. xacro gives their defaults.
    if path.endswith(".xacro") or "$(" in text or "xmlns:xacro" in text:
        text = expand_xacro(path, arguments)
    return RobotDescription.from_text(text, path, os.path.dirname(path))
