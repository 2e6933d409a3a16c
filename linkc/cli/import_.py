"""``linkc import``: a robot description (URDF, MJCF) as a linkc model file."""

from __future__ import annotations

from typing import Annotated

import typer

from linkc.cli.app import app
from linkc.cli.run import run, warn

#: largest mesh file copied beside an imported model
MAX_MESH_BYTES = 256 * 1024 * 1024


def read_mesh(path) -> bytes:
    """The bytes of a mesh to copy (size-limited; errors located at the file)."""
    from linkc.errors import Location, SourceError

    try:
        if path.stat().st_size > MAX_MESH_BYTES:
            raise SourceError(f"mesh larger than {MAX_MESH_BYTES} bytes", Location(str(path)))
        return path.read_bytes()
    except OSError as exc:
        raise SourceError(f"cannot read {path}: {exc.strerror or exc}",
                          Location(str(path))) from None


@app.command("import")
def import_command(
    source: Annotated[str, typer.Argument(help="The robot description: .urdf, or .xml/.mjcf "
                                          "(MJCF).")],
    output: Annotated[str, typer.Option("-o", "--output", help="The model file to write "
                                        "(.yaml); mesh paths are relative to it.")],
) -> None:
    """Import a URDF or MJCF robot as a linkc model (checked by compiling it first)."""

    def action() -> int:
        from pathlib import Path

        from linkc.api import compile_linkage
        from linkc.compiler.load import resolve_source
        from linkc.errors import UsageError
        from linkc.export.registry import RenderedFiles, write_set
        from linkc.interop import import_file, yaml_text
        from linkc.source import load_text

        if Path(output).suffix.lower() not in (".yaml", ".yml"):
            raise UsageError(f"-o must name a .yaml model file, got {output!r}")
        folder = Path(output).resolve().parent
        imported = import_file(source, folder, Path(output).stem)
        warn(imported.warnings)
        text = yaml_text(imported.document, source)
        # compiled before anything is written (without the geometry, whose meshes the
        # importer found and whose copies do not exist yet)
        bare = {k: v for k, v in imported.document.items() if k != "geometry"}
        compile_linkage(resolve_source(load_text(yaml_text(bare, source), output),
                                       base_dir=folder))
        copies = tuple((name, read_mesh(path)) for name, path in imported.copies)
        write_set(Path(output), RenderedFiles(text, copies))
        return 0

    run(action)
