"""Read a URDF or MJCF file into a compiled MuJoCo model whose geoms are all boxes.

Parser choice. Both formats go through MuJoCo's own parser (`mujoco.MjSpec`), so one
code path reads them and MuJoCo's compiler does the work that is easy to get wrong by
hand: default classes and `childclass`, `<include>`, `<frame>`, `fromto`, every
orientation form (quat, euler with `eulerseq`, axisangle, xyaxes, zaxis), and the angle
units of `<compiler angle=...>` (MJCF's default is degrees; URDF is radians): after
`compile()` every range, `ref` and `springref` is in radians. MJCF joints keep damping,
frictionloss, stiffness, springref, ref and range; MuJoCo's URDF reader maps
`<dynamics damping friction>` to damping and frictionloss, `<limit lower upper>` to the
range and `continuous` to an unlimited hinge. pinocchio's `buildModelFromUrdf` would also
read URDF, but it keeps fixed links only as frames (their geometry hangs off the moving
joint's frame) and loads meshes eagerly through assimp; yourdfpy would be one more
dependency for the half of the job MuJoCo already does.

What MuJoCo's URDF reader does by default that the box tree must not have, and is turned
off with a `<mujoco><compiler .../></mujoco>` extension element added to the URDF before
parsing (that element is MuJoCo's documented way to configure URDF import):
`fusestatic` (a fixed link such as a handle would be merged into its parent body: it must
stay a part), `discardvisual` (visual-only links would lose their only geometry) and
`strippath` (mesh paths relative to the URDF would lose their folders).

Before compiling, every mesh geom is measured (its vertices, read with trimesh, in the
geom frame: shapes.py) and replaced by a small placeholder box that keeps its pose, and
textures, materials and mesh assets are deleted, so a missing texture is no error and
MuJoCo never needs the mesh files; the placeholder's compiled pose composes with the
measured box. Masses come from the geoms (`inertiafromgeom`): URDF links without
`<inertial>` would otherwise not compile, and the box tree takes no mass from the file.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pinocchio as pin

from physint_ros.importers.errors import ModelImportError
from physint_ros.importers.shapes import (mesh_vertices, Obb, oriented_vertices, points_obb,
                                          primitive_obb, ShapeError)

UNSUPPORTED_URDF_JOINTS = ('planar', 'floating')
_URDF_COMPILER = {'discardvisual': 'false', 'fusestatic': 'false', 'strippath': 'false'}
_PLACEHOLDER = '__physint_geom_{}'


@dataclass(frozen=True)
class GeomBox:
    """One geom of the file as a box: its name in the file ('' when unnamed), the compiled
    body id, its position among that body's geoms (file order), whether it collides
    (contype or conaffinity non-zero: URDF <collision>, MJCF's default), and the box
    `body_M_box` (size in m) in the body frame."""

    name: str
    body: int
    index: int
    collision: bool
    size: np.ndarray
    body_M_box: pin.SE3


@dataclass(frozen=True)
class ReadModel:
    """The compiled model, the model's name in the file ('' when it has none) and the
    geoms as boxes (planes left out: a ground plane is scenery, not part of the object)."""

    mj: mujoco.MjModel
    name: str
    geoms: list[GeomBox]
    source: Path


def read_model(path: Path) -> ReadModel:
    """Parse a .urdf or MJCF .xml file and compile it with every geom as a box.
    Raises ModelImportError naming the file (and the joint, geom or mesh file)."""
    path = Path(path)
    if not path.is_file():
        raise ModelImportError(f'{path}: no such file')
    if path.suffix.lower() == '.urdf':
        spec = _urdf_spec(path)
    else:
        try:
            spec = mujoco.MjSpec.from_file(str(path))
        except (ValueError, RuntimeError) as err:
            raise ModelImportError(f'{path}: MuJoCo cannot parse the MJCF file: {err}') from None
    name = '' if spec.modelname in ('', 'MuJoCo Model') else spec.modelname
    _check_tree(spec, path)
    spec.compiler.fusestatic = False
    spec.compiler.discardvisual = False
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_TRUE
    mesh_dir = path.parent / (spec.meshdir or '')
    pending = _prepare_geoms(spec, path, mesh_dir)
    try:
        mj = spec.compile()
    except (ValueError, RuntimeError) as err:
        raise ModelImportError(f'{path}: MuJoCo cannot compile the model: {err}') from None
    return ReadModel(mj, name, _geom_boxes(mj, pending, path), path)


def _urdf_spec(path: Path) -> mujoco.MjSpec:
    """The URDF parsed by MuJoCo with fusestatic, discardvisual and strippath off (module
    docstring); planar and floating joints rejected by name first (MuJoCo would turn them
    into several joints or a free joint)."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        raise ModelImportError(f'{path}: not valid XML ({err})') from None
    if root.tag != 'robot':
        raise ModelImportError(f'{path}: expected a URDF <robot> element, got <{root.tag}>')
    for joint in root.iter('joint'):
        if joint.get('type') in UNSUPPORTED_URDF_JOINTS:
            raise ModelImportError(
                f'{path}: joint {joint.get("name")!r}: type {joint.get("type")!r} is not '
                f'supported (the box-tree model has revolute, continuous, prismatic and '
                f'fixed joints)')
    ext = root.find('mujoco')
    if ext is None:
        ext = ET.SubElement(root, 'mujoco')
    compiler = ext.find('compiler')
    if compiler is None:
        compiler = ET.SubElement(ext, 'compiler')
    compiler.attrib.update(_URDF_COMPILER)
    try:
        return mujoco.MjSpec.from_string(ET.tostring(root, encoding='unicode'))
    except (ValueError, RuntimeError) as err:
        raise ModelImportError(f'{path}: MuJoCo cannot parse the URDF file: {err}') from None


def _check_tree(spec: mujoco.MjSpec, path: Path) -> None:
    """What has no box-tree equivalent, named before MuJoCo's compiler reports it less
    clearly (a free joint below the top level, a massless moving body): ball and free
    joints, and bodies without geometry (box_tree.py checks the rest)."""
    for i, joint in enumerate(spec.joints):
        kind = mujoco.mjtJoint(joint.type).name.removeprefix('mjJNT_').lower()
        if kind in ('ball', 'free'):
            raise ModelImportError(
                f'{path}: body {joint.parent.name!r}: joint {joint.name or f"#{i}"!r}: type '
                f'{kind!r} is not supported (the box-tree model has revolute, continuous, '
                f'prismatic and fixed joints)')
    for body in list(spec.bodies)[1:]:                 # the first is the worldbody
        if not any(_kind(g.type) != 'plane' for g in body.geoms):
            raise ModelImportError(f'{path}: body {body.name!r} has no geometry (the '
                                   f'box-tree model needs a box for every part)')


@dataclass
class _Pending:
    placeholder: str
    name: str
    body: str
    index: int
    collision: bool
    kind: str
    vertices: np.ndarray | None        # a mesh's vertices in the geom frame


def _kind(geom_type) -> str:
    return mujoco.mjtGeom(geom_type).name.removeprefix('mjGEOM_').lower()


def _prepare_geoms(spec: mujoco.MjSpec, path: Path, mesh_dir: Path) -> list[_Pending]:
    """Name every geom uniquely, measure and replace the meshes, drop materials (module
    docstring). Returns the geoms to read back after compiling."""
    meshes = {m.name: m for m in spec.meshes}
    pending, per_body = [], {}
    for i, geom in enumerate(spec.geoms):
        body = geom.parent.name
        index = per_body.get(body, 0)
        per_body[body] = index + 1
        kind = _kind(geom.type)
        where = f'{path}: body {body!r}: geom {geom.name or index!r}'
        vertices = None
        if kind == 'mesh':
            vertices = _mesh_points(meshes.get(geom.meshname), geom.meshname, mesh_dir, where)
            geom.type = mujoco.mjtGeom.mjGEOM_BOX
            geom.size = [1e-3, 1e-3, 1e-3]
            geom.meshname = ''
        elif kind in ('hfield', 'sdf'):
            raise ModelImportError(f'{where}: geom type {kind!r} has no bounding box here '
                                   f'(box, sphere, capsule, cylinder, ellipsoid, mesh)')
        geom.material = ''
        placeholder = _PLACEHOLDER.format(i)
        pending.append(_Pending(placeholder, geom.name, body, index,
                                bool(geom.contype or geom.conaffinity), kind, vertices))
        geom.name = placeholder
    for element in list(spec.textures) + list(spec.materials) + list(spec.meshes) + \
            list(spec.skins):
        spec.delete(element)
    return pending


def _mesh_points(mesh, mesh_name: str, mesh_dir: Path, where: str) -> np.ndarray:
    if mesh is None:
        raise ModelImportError(f'{where}: unknown mesh {mesh_name!r}')
    scale = np.asarray(mesh.scale, dtype=float)
    refpos = np.asarray(mesh.refpos, dtype=float)
    refquat = np.asarray(mesh.refquat, dtype=float)
    if mesh.file:
        if '://' in mesh.file:
            raise ModelImportError(f'{where}: mesh file {mesh.file!r}: URIs (package://) are '
                                   f'not resolved; give a path relative to the model file')
        file = Path(mesh.file)
        file = file if file.is_absolute() else mesh_dir / file
        try:
            return mesh_vertices(file, scale, refpos, refquat)
        except ShapeError as err:
            raise ModelImportError(f'{where}: {err}') from None
    if len(mesh.uservert):
        return oriented_vertices(np.asarray(mesh.uservert), scale, refpos, refquat)
    raise ModelImportError(f'{where}: mesh {mesh_name!r} has neither a file nor vertices')


def _geom_boxes(mj: mujoco.MjModel, pending: list[_Pending], path: Path) -> list[GeomBox]:
    out = []
    for p in pending:
        if p.kind == 'plane':
            continue
        gid = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_GEOM, p.placeholder)
        w, x, y, z = (float(v) for v in mj.geom_quat[gid])
        body_M_geom = pin.SE3(pin.Quaternion(w, x, y, z).normalized().matrix(),
                              np.array(mj.geom_pos[gid], dtype=float))
        try:
            obb: Obb = points_obb(p.vertices) if p.vertices is not None else \
                primitive_obb(p.kind, mj.geom_size[gid])
        except ShapeError as err:
            raise ModelImportError(f'{path}: body {p.body!r}: geom '
                                   f'{p.name or p.index!r}: {err}') from None
        out.append(GeomBox(p.name, int(mj.geom_bodyid[gid]), p.index, p.collision, obb.size,
                           body_M_geom * obb.geom_M_box))
    return out
