"""Where the package's shipped files live, for a source checkout and for a colcon install.

Order: $PHYSINT_CONFIG_DIR, the checkout's config/ next to this package (editable
install, tests), then the ament index share directory (colcon install), then
<sys.prefix>/share/physint_ros/config (pip install).
"""
from __future__ import annotations

import os
from pathlib import Path
import sys

PACKAGE = 'physint_ros'


def config_dir() -> Path:
    """The directory holding objects/, hands/, scenarios/, params/ and the DDS profile."""
    env = os.environ.get('PHYSINT_CONFIG_DIR')
    if env:
        return Path(env)
    checkout = Path(__file__).resolve().parent.parent / 'config'
    if (checkout / 'objects').is_dir():
        return checkout
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(PACKAGE)) / 'config'
    except (ImportError, LookupError, ValueError):
        pass
    return Path(sys.prefix) / 'share' / PACKAGE / 'config'


def resolve_named(kind: str, name_or_path: str | os.PathLike, base: Path | None = None) -> Path:
    """Resolve a config reference: an existing path (absolute, or relative to `base`),
    else a name in config/<kind>/ with or without the .yaml suffix.

    Raises FileNotFoundError naming what was looked for.
    """
    candidate = Path(name_or_path)
    tried = []
    for path in ([base / candidate] if base is not None and not candidate.is_absolute() else []) \
            + [candidate]:
        tried.append(str(path))
        if path.is_file():
            return path
    stem = candidate.name[:-5] if candidate.name.endswith('.yaml') else candidate.name
    named = config_dir() / kind / f'{stem}.yaml'
    tried.append(str(named))
    if named.is_file():
        return named
    raise FileNotFoundError(f'no {kind} file {str(name_or_path)!r} (looked at: {", ".join(tried)})')
