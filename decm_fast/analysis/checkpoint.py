"""Checkpoints of a run's load steps, so that a long run killed mid-step resumes.

After every load step the run's state goes into ``DIR/.checkpoint/state.pkl``: the steps so
far (each with its field) and what the next step starts from (the contact pairs' states and
history). The file is written to a temporary name and renamed, so a run killed while writing
leaves the previous checkpoint whole. ``decm run SCENE --out DIR --resume`` continues after
the last step saved; every step is then computed exactly as the uninterrupted run computes
it (a bonded step from the loads alone; a contact step from the pair states before it), so
the result is the same.

A cracking run saves its steps and its working state (:class:`~.crack_state.CrackState`):
the cracks, their history, the last field and the crack face pairs' states. It rebuilds its
meshes, model and solver from the cracks on resuming (meshing is content-addressed: the
same meshes), and its next step is then the one the uninterrupted run makes. A killed
step's increments are made again from the step's start.

A checkpoint carries a key of the scene (its full definition) and of the package version;
one from another scene or version is refused with a clear error, as is one whose state is
not of the scene's kind (a run without cracks for a scene with cracks), before any work.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
from dataclasses import dataclass
from pathlib import Path

from ..scene import Scene, SceneError, scene_to_dict
from .crack_state import CrackState

NAME = ".checkpoint"


def scene_key(scene: Scene) -> str:
    """What a checkpoint must match: the scene's definition and the package version."""
    from .. import __version__

    text = json.dumps(scene_to_dict(scene), sort_keys=True, default=repr)
    return hashlib.sha1(f"{__version__}\n{text}".encode()).hexdigest()


@dataclass
class Saved:
    """A checkpoint's content: the steps done, and what the next step starts from."""

    key: str
    steps: list
    # a cracking run's state; a contact run's pair states and contact history; or None
    carry: CrackState | tuple | None = None
    scene: dict | None = None  # the scene's definition (``scene_to_dict``), to resume by DIR


class Checkpoint:
    """The checkpoint of a run of ``scene`` writing into ``directory``."""

    def __init__(self, directory: str | Path, scene: Scene):
        self.folder = Path(directory) / NAME
        self.path = self.folder / "state.pkl"
        self.key = scene_key(scene)
        self.scene = scene

    def save(self, steps: list, carry=None) -> None:
        """Keep the steps done so far and what the next one starts from (atomically)."""
        self.folder.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_suffix(".tmp")
        with open(tmp, "wb") as f:
            pickle.dump(Saved(self.key, list(steps), carry, scene_to_dict(self.scene)), f,
                        protocol=pickle.HIGHEST_PROTOCOL)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.path)

    @staticmethod
    def saved_scene(directory: str | Path) -> Scene:
        """The scene whose checkpoint ``directory`` holds (``decm run --resume DIR``)."""
        from ..scene import scene_from_dict

        saved = _read(Path(directory))
        try:
            return scene_from_dict(saved.scene, name=saved.scene.get("name", "scene"))
        except SceneError:
            raise
        except Exception as err:  # a state saved by another version
            raise SceneError("--resume", str(directory), f"holds a scene that cannot be read "
                             f"({err})") from None

    def load(self) -> Saved:
        """The saved state, or :class:`SceneError` naming ``--resume`` when there is none, it
        belongs to another scene or version, or it is not the state of a run of the scene's
        kind (a scene with cracks resumes from a :class:`~.crack_state.CrackState`)."""
        saved = _read(self.folder.parent)
        if saved.key != self.key:
            raise SceneError("--resume", str(self.folder.parent), "holds the checkpoint of "
                             "another scene or version of decm_fast: run without --resume")
        cracking = self.scene.fracture is not None or bool(self.scene.cracks)
        if cracking and not isinstance(saved.carry, CrackState):
            raise SceneError("--resume", self.scene.name, "holds the checkpoint of a run "
                             "without cracks: run without --resume")
        return saved

    def clear(self) -> None:
        """Remove the checkpoint (the run has finished and written its results)."""
        for p in (self.path, self.path.with_suffix(".tmp")):
            if p.exists():
                p.unlink()
        if self.folder.exists() and not any(self.folder.iterdir()):
            self.folder.rmdir()


def _read(directory: Path) -> Saved:
    """The state saved in ``directory``, or :class:`SceneError` naming ``--resume``."""
    path = directory / NAME / "state.pkl"
    if not path.is_file():
        raise SceneError("--resume", str(directory), f"holds no checkpoint ({NAME}/state.pkl) "
                         "to resume from")
    try:
        with open(path, "rb") as f:
            saved = pickle.load(f)
    except Exception as err:
        raise SceneError("--resume", str(path), f"cannot be read ({err})") from None
    if not isinstance(saved, Saved):
        raise SceneError("--resume", str(directory), "holds the checkpoint of another "
                         "version of decm_fast: run without --resume")
    return saved
