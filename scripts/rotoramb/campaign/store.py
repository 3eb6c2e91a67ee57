"""What a campaign keeps on disk, so that an interrupted one resumes without redoing anything
finished:

- `journal.jsonl`: one JSON line per finished case (its id, "ok" or "failed", the signature or
  the error, the time it took), appended and fsync'ed as each case finishes; a line cut short by
  a kill is ignored on reading;
- `states/<group id>.fmustate`: each group's serialized FMU states at the branch point;
- `traces/<case id>.npz`: the spectra and orbits the report plots.
"""

from __future__ import annotations

import json
import os
import struct
from pathlib import Path

import numpy as np

from .pair import PairState

_MAGIC = b"RAMBPAIR"


class Journal:
    """The append-only record of finished cases."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)

    def load(self) -> dict[str, dict]:
        """Case id -> its last complete record."""
        records: dict[str, dict] = {}
        if not self.path.exists():
            return records
        with open(self.path, "rb") as f:
            for line in f:
                if not line.endswith(b"\n"):
                    break  # the last line, cut short
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError:
                    continue
                records[rec["id"]] = rec
        return records

    def append(self, record: dict) -> None:
        line = json.dumps(record, allow_nan=True) + "\n"
        self._truncate_partial_line()
        with open(self.path, "a") as f:
            f.write(line)
            f.flush()
            os.fsync(f.fileno())

    def _truncate_partial_line(self) -> None:
        """Drops a last line left without its newline by a kill, so the next record starts on
        its own line."""
        if not self.path.exists() or self.path.stat().st_size == 0:
            return
        with open(self.path, "rb+") as f:
            f.seek(-1, os.SEEK_END)
            if f.read(1) == b"\n":
                return
            f.seek(0)
            data = f.read()
            f.truncate(data.rfind(b"\n") + 1)


class StateStore:
    """Serialized pair states by group id, written atomically."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)

    def path(self, group_id: str) -> Path:
        return self.folder / f"{group_id}.fmustate"

    def has(self, group_id: str) -> bool:
        return self.path(group_id).is_file()

    def save(self, group_id: str, state: PairState) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        blob = _MAGIC + struct.pack("<qQQ", state.k, len(state.rotor), len(state.amb)) + state.rotor + state.amb
        _atomic_write(self.path(group_id), blob)

    def load(self, group_id: str) -> PairState:
        blob = self.path(group_id).read_bytes()
        if not blob.startswith(_MAGIC):
            raise ValueError(f"{self.path(group_id)} is not a saved pair state")
        head = len(_MAGIC)
        k, n_rotor, n_amb = struct.unpack_from("<qQQ", blob, head)
        body = head + struct.calcsize("<qQQ")
        if len(blob) != body + n_rotor + n_amb:
            raise ValueError(f"{self.path(group_id)} is truncated")
        return PairState(k, blob[body:body + n_rotor], blob[body + n_rotor:])


class TraceStore:
    """The report's spectra and orbits by case id."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)

    def save(self, case_id: str, trace: dict[str, np.ndarray]) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        tmp = self.folder / f".{case_id}.tmp.npz"
        np.savez_compressed(tmp, **trace)
        os.replace(tmp, self.folder / f"{case_id}.npz")

    def load(self, case_id: str) -> dict[str, np.ndarray] | None:
        p = self.folder / f"{case_id}.npz"
        if not p.is_file():
            return None
        with np.load(p) as z:
            return {k: z[k] for k in z.files}


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
