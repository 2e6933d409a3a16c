"""Loading model files: source -> document -> resolved model, attachments inlined.

:class:`ModelLoader` reads and validates a file, resolves it (:mod:`linkc.compiler.resolve`)
and inlines its ``attach:`` entries (:mod:`linkc.compiler.attach`), passing itself as the
loader of the attached files, so neither of those two modules imports the other.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from linkc.compiler.attach import inline_attachments
from linkc.compiler.resolve import resolve
from linkc.compiler.resolved import ResolvedModel


def base_dir_of(source: Any) -> Path:
    """The folder a source's relative paths (meshes, attachments) are resolved against."""
    path = Path(str(source.path))
    return path.parent if path.is_file() else Path.cwd()


class ModelLoader:
    """Loads model files and the files they attach (one loader per top-level load);
    ``keep_expect_problems``: the top-level file's ``expect:`` problems are kept on its
    expectations (``linkc check`` reports them with the other mismatches) instead of
    raised."""

    def __init__(self, *, keep_expect_problems: bool = False) -> None:
        self.keep_expect_problems = keep_expect_problems

    def load_source(self, source: Any, *, base_dir: str | os.PathLike[str] | None = None,
                    stack: tuple[str, ...] = ()) -> ResolvedModel:
        """Validate and resolve a loaded ``linkc.source.SourceDocument``; ``stack`` holds
        the real paths of the files attaching this one (cycle detection)."""
        from linkc.schema import validate_document
        from linkc.schema.validate import validate_keeping_expect

        keep = self.keep_expect_problems and not stack
        document, problems = (validate_keeping_expect(source) if keep
                              else (validate_document(source), []))
        folder = Path(base_dir) if base_dir is not None else base_dir_of(source)
        model = resolve(document, source, base_dir=folder, keep_expect_problems=keep,
                        expect_problems=problems)
        if not document.attach:
            return model
        return inline_attachments(model, document, source, folder, stack, self.load_attached)

    def load_attached(self, display: str, stack: tuple[str, ...]) -> ResolvedModel:
        """Load an attached file (``display``: its path as shown in messages)."""
        from linkc.source import load_source

        return self.load_source(load_source(display), stack=stack)

    def load(self, path: str | os.PathLike[str]) -> ResolvedModel:
        """Load, validate and resolve the model file at ``path``."""
        from linkc.source import load_source

        return self.load_source(load_source(path))


def load_model(path: str | os.PathLike[str]) -> ResolvedModel:
    """Load, validate and resolve the model file at ``path`` (attachments inlined)."""
    return ModelLoader().load(path)


def resolve_source(source: Any, *, base_dir: str | os.PathLike[str] | None = None,
                   keep_expect_problems: bool = False) -> ResolvedModel:
    """Validate and resolve an already loaded source (attachments inlined); see
    :class:`ModelLoader` for ``keep_expect_problems``."""
    return ModelLoader(keep_expect_problems=keep_expect_problems).load_source(
        source, base_dir=base_dir)
