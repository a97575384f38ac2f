"""Articulated objects from URDF and MJCF files as box-tree object models (DESIGN.md,
Running it: physint-import; issue 13).

Outside the core because it parses with MuJoCo (reader.py: why MuJoCo's parser, for both
formats); geometry becomes boxes in shapes.py, the body tree becomes the box tree in
box_tree.py. Importing this package registers the `.urdf` and `.xml` suffixes with
core.object_model.load_object_model, so scenario `model:` entries, the object-model
server and physint-plan read such files directly, converted on load; physint_ros's
package __init__ imports it, so every process of the project has them. MuJoCo and
trimesh are imported only when a file is actually converted.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from physint_ros.core.object_model import (object_model_from_dict, ObjectModel,
                                           register_model_format)
from physint_ros.importers.errors import ModelImportError

SUFFIXES = ('.urdf', '.xml')

__all__ = ['import_model', 'import_model_dict', 'model_yaml', 'ModelImportError', 'SUFFIXES']


def import_model_dict(path: str | Path, name: str | None = None) -> dict[str, Any]:
    """The box-tree model mapping (config/objects/*.yaml format) of a URDF or MJCF file;
    `name` overrides the file's model name. Raises ModelImportError naming the file."""
    from physint_ros.importers.box_tree import box_tree_dict
    from physint_ros.importers.reader import read_model
    path = Path(path)
    if path.suffix.lower() not in SUFFIXES:
        raise ModelImportError(f'{path}: expected a .urdf or MJCF .xml file')
    return box_tree_dict(read_model(path), name)


def import_model(path: str | Path, name: str | None = None) -> ObjectModel:
    """The validated ObjectModel of a URDF or MJCF file (the same checks as a YAML model;
    errors name the file)."""
    return object_model_from_dict(import_model_dict(path, name), str(path))


def model_yaml(data: dict[str, Any], source: str | Path | None = None) -> str:
    """The YAML text of a model mapping, lists in flow style like the hand-written files."""
    header = f'# Imported from {source} by physint-import.\n' if source is not None else ''
    return header + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=99)


for _suffix in SUFFIXES:
    register_model_format(_suffix, import_model)
