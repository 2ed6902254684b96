"""Staged outputs: a command's files appear only when the whole run succeeds.

Each output is written under a private temporary folder first; ``commit``
then creates the destination folders and moves every file into place (a
rename within the destination folder, so no reader ever sees half a file),
and ``discard`` throws the staged files away. An existing destination is
refused unless ``force`` is given. A folder output keeps a manifest of the
files it wrote, so that a later run replaces exactly those.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

MANIFEST = ".ski-pin-manifest.json"


class Outputs:
    """The staged outputs of one command run.

    Parameters
    ----------
    force
        Replace existing outputs instead of refusing them.
    """

    def __init__(self, force: bool = False) -> None:
        self.force = force
        self._tmp: Path | None = None
        self._files: list[tuple[Path, Path]] = []
        self._folders: list[tuple[Path, Path]] = []

    def _stage(self) -> Path:
        if self._tmp is None:
            self._tmp = Path(tempfile.mkdtemp(prefix="ski-pin-"))
        return self._tmp

    def file(self, final: str | Path) -> Path:
        """A staging path for the file ``final``; refuses an existing one."""
        final = Path(final)
        if final.is_dir():
            raise IsADirectoryError(
                f"{final} is a folder; give a file name (nothing was written)"
            )
        if final.exists() and not self.force:
            raise FileExistsError(
                f"{final} exists; pass --force to replace it (nothing was written)"
            )
        staged = self._stage() / f"{len(self._files)}_{final.name}"
        self._files.append((staged, final))
        return staged

    def folder(self, final: str | Path) -> Path:
        """A staging folder for the report folder ``final``.

        An earlier run's report there (a manifest, or a ``summary.json``) is
        refused unless ``force``; with ``force`` the files listed in its
        manifest are removed on commit, and nothing else in the folder is
        touched.
        """
        final = Path(final)
        earlier = (final / MANIFEST).exists() or (final / "summary.json").exists()
        if earlier and not self.force:
            raise FileExistsError(
                f"{final} holds an earlier report; pass --force to replace it "
                "(nothing was written)"
            )
        if final.exists() and not final.is_dir():
            raise NotADirectoryError(f"{final} is a file, not a folder")
        staged = self._stage() / f"dir{len(self._folders)}"
        staged.mkdir()
        self._folders.append((staged, final))
        return staged

    def commit(self) -> None:
        """Move every staged output into place (folders created as needed)."""
        for staged, final in self._files:
            if staged.exists():
                _place(staged, final)
        for staged, final in self._folders:
            final.mkdir(parents=True, exist_ok=True)
            old = final / MANIFEST
            if old.exists():
                for name in json.loads(old.read_text()).get("files", []):
                    target = final / name
                    if target.is_file() and target.parent == final:
                        target.unlink()
            names = sorted(p.name for p in staged.iterdir() if p.is_file())
            for name in names:
                _place(staged / name, final / name)
            (final / MANIFEST).write_text(
                json.dumps({"written_by": "ski-pin", "files": names}, indent=1) + "\n"
            )
        self.discard()

    def discard(self) -> None:
        """Throw the staged files away (nothing reaches the destinations)."""
        if self._tmp is not None:
            shutil.rmtree(self._tmp, ignore_errors=True)
            self._tmp = None


def _place(staged: Path, final: Path) -> None:
    """Copy beside the destination, then rename over it (atomic on POSIX)."""
    partial = final.with_name(f".{final.name}.partial")
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(staged, partial)
        os.replace(partial, final)
    except OSError as exc:
        if partial.exists():
            partial.unlink()
        raise OSError(f"cannot write {final}: {exc.strerror or exc}") from None
