"""linkc.interop: importers of robot descriptions (URDF, MJCF) into format v1 documents.

An importer reads the file safely (:mod:`linkc.interop.xml_tree`) and returns an
:class:`~linkc.interop.document.Imported` document; it knows nothing of the compiler.
"""

from __future__ import annotations

import os
from pathlib import Path

from linkc.errors import UsageError
from linkc.interop.document import Imported, yaml_text

#: importer of each file suffix: (module, function)
IMPORTERS = {".urdf": ("linkc.interop.urdf", "import_urdf"),
             ".xml": ("linkc.interop.mjcf", "import_mjcf"),
             ".mjcf": ("linkc.interop.mjcf", "import_mjcf")}

__all__ = ["IMPORTERS", "Imported", "import_file", "yaml_text"]


def import_file(path: str | os.PathLike[str], output_folder: str | os.PathLike[str] = ".",
                stem: str = "model") -> Imported:
    """Import the robot description at ``path`` (by its suffix: .urdf, .xml/.mjcf) for
    the model file ``output_folder/stem.yaml``."""
    import importlib

    suffix = Path(path).suffix.lower()
    if suffix not in IMPORTERS:
        raise UsageError(f"{os.fspath(path)!r}: linkc imports {', '.join(IMPORTERS)} files, "
                         f"not {suffix or 'files without a suffix'}")
    module, function = IMPORTERS[suffix]
    return getattr(importlib.import_module(module), function)(path, output_folder, stem)
