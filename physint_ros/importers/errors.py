"""The importers' error type, apart from reader.py so that catching it needs no MuJoCo."""
from physint_ros.core.object_model import ObjectModelError


class ModelImportError(ObjectModelError):
    """A URDF / MJCF file that cannot become a box-tree model; names the file and element."""
