"""A result folder is written completely or not at all: files go to a hidden sibling folder that is
renamed into place at the end."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

import yaml

from orchestrator.errors import InputError


class ResultFolder:
    """`with ResultFolder(out) as folder: folder.write_json(...)`; on leaving, the folder appears."""

    def __init__(self, path: Path, overwrite: bool = False) -> None:
        self.path = Path(path)
        if self.path.exists() and not self.path.is_dir():
            raise InputError(f"--out {self.path}: exists and is not a folder")
        if self.path.is_dir() and any(self.path.iterdir()) and not overwrite:
            raise InputError(f"--out {self.path}: folder exists and is not empty (choose another or pass --force)")
        self.overwrite = overwrite
        self.staging: Path | None = None

    def __enter__(self) -> "ResultFolder":
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.staging = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", dir=self.path.parent))
        return self

    def file(self, name: str) -> Path:
        assert self.staging is not None
        return self.staging / name

    def write_json(self, name: str, data: Any) -> None:
        self.file(name).write_text(json.dumps(data, indent=2, sort_keys=False, default=str) + "\n")

    def write_yaml(self, name: str, data: Any) -> None:
        self.file(name).write_text(yaml.safe_dump(data, sort_keys=False))

    def __exit__(self, exc_type, exc, tb) -> None:  # noqa: ANN001
        assert self.staging is not None
        if exc_type is not None:
            shutil.rmtree(self.staging, ignore_errors=True)
            return
        if self.path.exists():
            old = self.path.with_name(f".{self.path.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            os.replace(self.path, old)
            os.replace(self.staging, self.path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(self.staging, self.path)
