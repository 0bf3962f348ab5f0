"""Copy the course into a learner's home without ever overwriting their work.

Called by the hub before each learner's server starts (``jupyterhub_config.py``), and
by hand: ``python classroom/deliver.py HOME [COURSE]``. It follows nbgitpuller's merge
rule for files: a course file the learner has not got is copied in; one they have not
changed since it was delivered is replaced by the course's new version; one they have
changed is left as they made it, and the new version is put beside it as
``NAME.new.ipynb`` (the first time it differs), so nothing the learner wrote is lost and
nothing new is kept from them. What was delivered is remembered, by content hash, in
``HOME/course/.delivered.json``.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sys
from pathlib import Path

COURSE = Path(__file__).resolve().parent.parent / "notebooks"
FOLDER = "course"
MANIFEST = ".delivered.json"


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def deliver(home: Path, course: Path = COURSE, owner: tuple[int, int] | None = None) -> dict:
    """Bring ``home/course/`` up to date with ``course`` (the notebooks, solutions
    included); return what happened to each file: copied, updated, kept (changed by the
    learner, new version beside it) or unchanged. ``owner``: (uid, gid) the copies get."""
    target = home / FOLDER
    manifest_path = target / MANIFEST
    delivered = json.loads(manifest_path.read_text()) if manifest_path.exists() else {}
    report = {}
    for source in sorted(p for p in course.rglob("*.ipynb") if ".ipynb_checkpoints" not in p.parts):
        name = str(source.relative_to(course))
        mine, new = target / name, digest(source)
        if not mine.exists():
            action = "copied"
        elif digest(mine) == new:
            action = "unchanged"
        elif digest(mine) == delivered.get(name):
            action = "updated"
        else:
            action = "kept"
        if action in ("copied", "updated"):
            _copy(source, mine, owner)
        elif action == "kept":
            beside = mine.with_suffix(".new.ipynb")
            if not beside.exists() or digest(beside) != new:
                _copy(source, beside, owner)
        if action != "kept":
            delivered[name] = new
        report[name] = action
    target.mkdir(parents=True, exist_ok=True)
    manifest_path.write_text(json.dumps(delivered, indent=1, sort_keys=True))
    if owner:
        os.chown(manifest_path, *owner)
    return report


def _copy(source: Path, target: Path, owner: tuple[int, int] | None) -> None:
    made = []
    folder = target.parent
    while not folder.exists():
        made.append(folder)
        folder = folder.parent
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(source, target)
    if owner:
        for path in (target, *made):
            os.chown(path, *owner)


if __name__ == "__main__":
    home = Path(sys.argv[1])
    course = Path(sys.argv[2]) if len(sys.argv) > 2 else COURSE
    for name, action in deliver(home, course).items():
        print(f"{action:>9}  {name}")
