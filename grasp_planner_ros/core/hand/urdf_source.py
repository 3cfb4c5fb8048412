"""Where a hand's URDF text and its mesh files come from, as ROS users have them.

- xacro sources (``*.xacro``) are expanded with the ``xacro`` package, with arguments;
  ``$(find <pkg>)`` in them (included files too) is resolved like ``package://<pkg>``
  below, so a package in a source tree needs no install;
- ``package://<pkg>/<path>`` is resolved, in order, through the ament index
  (``AMENT_PREFIX_PATH``: ``<prefix>/share/<pkg>``, then the Python environment's own
  prefixes: ``sys.prefix``, where the ROS wheels install, and ``cmeel.prefix`` in
  site-packages, where pip installs example-robot-data), ``ROS_PACKAGE_PATH`` (a folder
  named ``<pkg>`` or holding a package.xml that names it, at most three levels down),
  and an upward search from the URDF file (an ancestor folder named ``<pkg>`` or whose
  package.xml names it, or one that holds a ``<pkg>`` folder);
- ``file://`` URIs are absolute paths; any other filename is relative to the URDF.
A name that cannot be resolved is a PlannerInputError that names the URI and where it
was looked for.
"""
from __future__ import annotations

import os
import re
import site
import sys
import threading
import xml.etree.ElementTree as ET
from functools import lru_cache
from pathlib import Path

from ..base.errors import PlannerInputError

_XACRO_LOCK = threading.Lock()  # $(find) is resolved by swapping xacro's resolver in
_PACKAGE_NAME = re.compile(r'<name>\s*([^<\s]+)\s*</name>')


def load_urdf_text(path: Path, args: dict[str, str] | None = None) -> str:
    """Return the URDF XML of ``path``; xacro files are expanded with ``args`` (name -> value)."""
    if path.suffix != '.xacro':
        if args:
            raise PlannerInputError(str(path), 'urdf_args are given but the file is not xacro')
        try:
            return path.read_text()
        except OSError as exc:
            raise PlannerInputError(str(path), f'cannot read URDF: {exc.strerror}') from None
    if not path.is_file():
        raise PlannerInputError(str(path), 'cannot read xacro file: no such file')
    import xacro
    import xacro.substitution_args as substitution

    def find(package: str) -> str:  # xacro's $(find): the ament index only
        folder, looked = package_folder(package, path)
        if folder is None:
            raise PlannerInputError(f'$(find {package})', f'package not found; looked in '
                                    f'{", ".join(looked)}')
        return str(folder)
    with _XACRO_LOCK:
        ament_only, substitution._eval_find = substitution._eval_find, find
        try:
            doc = xacro.process_file(str(path), mappings={str(k): str(v)
                                                          for k, v in (args or {}).items()})
        except Exception as exc:  # xacro raises its own XacroException and plain errors
            text = str(exc).replace('\n', ' ') or type(exc).__name__
            raise PlannerInputError(str(path), f'xacro expansion failed: {text}') from None
        finally:
            substitution._eval_find = ament_only
    return doc.toxml()


def _names_package(folder: Path, package: str) -> bool:
    """Whether ``folder`` is the package: named so, or its package.xml names it."""
    manifest = folder / 'package.xml'
    if manifest.is_file():
        try:
            found = _PACKAGE_NAME.search(manifest.read_text(errors='replace'))
        except OSError:
            found = None
        if found:
            return found.group(1) == package
    return folder.name == package


@lru_cache(maxsize=256)
def _search_path(package: str, roots: tuple[str, ...], depth: int = 3) -> Path | None:
    for root in roots:
        level = [Path(root)]
        for _ in range(depth + 1):
            nxt = []
            for folder in level:
                if not folder.is_dir():
                    continue
                if _names_package(folder, package):
                    return folder
                try:
                    nxt += sorted(p for p in folder.iterdir() if p.is_dir())
                except OSError:
                    continue
            level = nxt
    return None


def package_folder(package: str, urdf: Path) -> tuple[Path | None, list[str]]:
    """Find the folder of ``package`` (module doc order); also return the places looked in."""
    looked = []
    prefixes = list(filter(None, os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)))
    prefixes += [sys.prefix] + [str(Path(p) / 'cmeel.prefix') for p in site.getsitepackages()]
    for prefix in prefixes:
        share = Path(prefix) / 'share' / package
        looked.append(str(share))
        if share.is_dir():
            return share, looked
    ros_path = tuple(filter(None, os.environ.get('ROS_PACKAGE_PATH', '').split(os.pathsep)))
    if ros_path:
        looked.append('ROS_PACKAGE_PATH')
        found = _search_path(package, ros_path)
        if found is not None:
            return found, looked
    looked.append(f'the folders above {urdf.parent}')
    for folder in urdf.resolve().parents:
        if _names_package(folder, package):
            return folder, looked
        if (folder / package).is_dir():
            return folder / package, looked
    return None, looked


def resolve_uri(uri: str, urdf: Path, what: str) -> Path:
    """Return the file a ``filename`` names (``urdf``: the file it is in, for relative names).

    ``what`` says what the file is for, in error messages (e.g. "mesh of link 'tip'").
    """
    if uri.startswith('package://'):
        package, _, rest = uri[len('package://'):].partition('/')
        folder, looked = package_folder(package, urdf)
        if folder is None:
            raise PlannerInputError(uri, f'package {package!r} ({what}) not found; looked in '
                                    f'{", ".join(looked)}')
        return folder / rest
    if uri.startswith('file://'):
        return Path(uri[len('file://'):])
    return (urdf.parent / uri).resolve()


def normalised_urdf(text: str, where: str, root_link: str | None = None,
                    root_where: str | None = None,
                    mimic: dict[str, tuple[str, float, float]] | None = None) -> str:
    """URDF text the planner's kinematics can take.

    Continuous joints become revolute ones over [-pi, pi] (pinocchio would give them two
    configuration values); with ``root_link``, only that link and what lies below it are
    kept: the hand is rooted at the palm, and a hand inside a whole robot's URDF (an arm,
    a humanoid) is planned alone, its palm pose being the root link's pose whatever the
    joints above it do. ``mimic`` (joint -> (leader, multiplier, offset)) sets those
    joints' couplings, replacing the URDF's (a published file may name a leader that
    does not exist). Errors about the root link and the couplings name ``root_where``
    (the file that names them), if given.
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise PlannerInputError(where, f'malformed URDF XML: {exc}') from None
    if root.tag != 'robot':
        raise PlannerInputError(where, 'not a URDF: the root element is not <robot>')
    for joint in root.findall('joint'):
        if joint.get('type') == 'continuous':
            joint.set('type', 'revolute')
            limit = joint.find('limit')
            if limit is None:
                limit = ET.SubElement(joint, 'limit', {'effort': '1', 'velocity': '1'})
            limit.set('lower', repr(-3.141592653589793))
            limit.set('upper', repr(3.141592653589793))
    if mimic:
        _set_mimic(root, mimic, root_where or where)
    if root_link is not None:
        _keep_below(root, root_link, root_where or where)
    return ET.tostring(root, encoding='unicode')


def _set_mimic(root: ET.Element, mimic: dict[str, tuple[str, float, float]],
               where: str) -> None:
    """Replace the <mimic> element of each joint named in ``mimic``."""
    joints = {j.get('name'): j for j in root.findall('joint')}
    for name, (leader, multiplier, offset) in mimic.items():
        for joint in (name, leader):
            if joint not in joints:
                raise PlannerInputError(where, f'mimic: {joint!r} is not a joint of the URDF')
        elem = joints[name]
        for old in elem.findall('mimic'):
            elem.remove(old)
        ET.SubElement(elem, 'mimic', {'joint': leader, 'multiplier': repr(float(multiplier)),
                                      'offset': repr(float(offset))})


def _keep_below(root: ET.Element, root_link: str, where: str) -> None:
    """Drop every link and joint not below ``root_link`` (module doc of normalised_urdf)."""
    links = {link.get('name') for link in root.findall('link')}
    if root_link not in links:
        raise PlannerInputError(where, f'root_link {root_link!r} is not a link of the URDF')
    joints = root.findall('joint')
    parent_of = {}
    for j in joints:
        child, parent = j.find('child'), j.find('parent')
        if child is None or parent is None:
            raise PlannerInputError(where, f'joint {j.get("name")!r} lacks a parent or child')
        parent_of[child.get('link')] = (j, parent.get('link'))
    keep = {root_link}
    grew = True
    while grew:
        grew = False
        for child, (_, parent) in parent_of.items():
            if parent in keep and child not in keep:
                keep.add(child)
                grew = True
    for elem in list(root):
        if elem.tag == 'link' and elem.get('name') not in keep:
            root.remove(elem)
        elif elem.tag == 'joint' and elem.find('child').get('link') not in keep - {root_link}:
            root.remove(elem)
