"""Outputs are written into a private staging folder beside the destination, verified, and
moved into place together; a failure at any point leaves the previous output as it was.

Layout of one output ``morph/cat.usdc``::

    morph/cat.usdc            the stage
    morph/cat_textures/       its EXRs, referenced by relative asset paths
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile

from .errors import OutputError, WriteError, quote_path, safe_text

STAGE_EXTENSIONS = (".usda", ".usdc", ".usd")


def texture_dir_name(output: str) -> str:
    """The folder, beside ``output``, that holds its textures."""
    return os.path.splitext(os.path.basename(output))[0] + "_textures"


def _same(a: str, b: str) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def check_output(output: str, inputs: list[str], force: bool) -> None:
    """Refuse an output that cannot be written, is an input, or exists without ``force``."""
    ext = os.path.splitext(output)[1].lower()
    if ext not in STAGE_EXTENSIONS:
        raise OutputError(f"output {quote_path(output)} must end in .usdc, .usda or .usd; change -o.")
    for path in inputs:
        if path and os.path.exists(path) and os.path.exists(output) and _same(path, output):
            raise OutputError(f"output {quote_path(output)} is the input {quote_path(path)}; write to another file with -o.")
        if path and os.path.abspath(path).startswith(os.path.abspath(_textures_of(output)) + os.sep):
            raise OutputError(f"input {quote_path(path)} lies in the output's texture folder, which the morph replaces; move it or change -o.")
    if os.path.isdir(output):
        raise OutputError(f"output {quote_path(output)} is a directory; give a file name like {os.path.join(output, 'morph.usdc')}.")
    if not force:
        for path in (output, _textures_of(output)):
            if os.path.exists(path):
                raise OutputError(f"output {quote_path(path)} exists; pass --force to replace it.")


def _textures_of(output: str) -> str:
    return os.path.join(os.path.dirname(os.path.abspath(output)), texture_dir_name(output))


def _fsync_tree(root: str) -> None:
    for folder, _dirs, files in os.walk(root):
        for name in files:
            fd = os.open(os.path.join(folder, name), os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        _fsync_dir(folder)


def _fsync_dir(path: str) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


class Staging:
    """A private folder beside the destination, mirroring the output's layout."""

    def __init__(self, output: str):
        self.output = os.path.abspath(output)
        self.parent = os.path.dirname(self.output)
        try:
            os.makedirs(self.parent, exist_ok=True)
            self.root = tempfile.mkdtemp(prefix="." + os.path.basename(output) + ".staging-", dir=self.parent)
        except OSError as exc:
            raise OutputError(f"cannot write in {quote_path(self.parent)}: {safe_text(exc.strerror or exc)}; choose a writable -o.") from None
        self.stage_path = os.path.join(self.root, os.path.basename(self.output))
        self.texture_dir = os.path.join(self.root, texture_dir_name(self.output))
        os.makedirs(self.texture_dir)

    def texture_path(self, name: str) -> str:
        return os.path.join(self.texture_dir, name)

    @staticmethod
    def texture_asset(output: str, name: str) -> str:
        """The asset path of a texture, relative to the output layer."""
        return "./" + texture_dir_name(output) + "/" + name

    def commit(self) -> None:
        """Move the staged stage and textures into place; undo on failure."""
        final_tex = _textures_of(self.output)
        old_tex = None
        try:
            _fsync_tree(self.root)
            if os.path.exists(final_tex):
                old_tex = final_tex + ".old-" + os.path.basename(self.root)
                os.replace(final_tex, old_tex)
            os.replace(self.texture_dir, final_tex)
            try:
                os.replace(self.stage_path, self.output)
            except OSError:
                os.replace(final_tex, self.texture_dir)
                if old_tex:
                    os.replace(old_tex, final_tex)
                    old_tex = None
                raise
            _fsync_dir(self.parent)
        except OSError as exc:
            raise WriteError(f"cannot move the output into {quote_path(self.output)}: {safe_text(exc.strerror or exc)}; the previous output is unchanged.") from None
        finally:
            if old_tex:
                shutil.rmtree(old_tex, ignore_errors=True)
            self.discard()

    def discard(self) -> None:
        shutil.rmtree(self.root, ignore_errors=True)

    def __enter__(self) -> "Staging":
        return self

    def __exit__(self, *exc) -> None:
        self.discard()
