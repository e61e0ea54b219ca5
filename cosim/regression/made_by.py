"""Which controller a regression reference was made by, and which one its check flies: a
registered law by its name, a user's controller FMU by its name, its file and its sha256
(cosim/laws/external.py), so that an FMU named hinf.fmu is never taken for the law hinf and a
reference made by a user's FMU flies that FMU again, from any working folder."""
from dataclasses import dataclass
import json
from pathlib import Path

from ..laws.external import ControllerInterfaceError, ExternalController, check, is_fmu_path
from ..laws.registry import NAMES as LAWS
from .reference import ReferenceError


@dataclass(frozen=True)
class Controller:
    name: str            # as run.json and the reference record it: a law's, or the FMU's ('mine.fmu')
    fmu: Path = None     # a user's FMU: its file
    sha256: str = None   # and its digest, where recorded

    @property
    def external(self):
        return self.fmu is not None or is_fmu_path(self.name)

    def __str__(self):
        return self.name


def of(controller):
    """The record of a law's name or a checked ExternalController."""
    if isinstance(controller, ExternalController):
        return Controller(str(controller), controller.path, controller.digest)
    return Controller(str(controller))


def of_reference(header):
    """What a reference's header says made it; None where it says nothing."""
    name = header.get("controller")
    return Controller(name, header.get("controller-fmu"), header.get("controller-sha256")) if name else None


def of_run(folder):
    """What a results folder's run.json says flew it; None where it names no controller."""
    try:
        run = json.loads((Path(folder) / "run.json").read_text())
        name = run.get("controller")
    except (OSError, ValueError, AttributeError):
        return None
    if not isinstance(name, str):
        return None
    fmu, sha256 = run.get("controller_fmu"), run.get("controller_sha256")
    return Controller(name, Path(fmu) if isinstance(fmu, str) and fmu else None,
                      sha256 if isinstance(sha256, str) else None)


def same(made, other):
    """Whether `other` is the controller that made a reference: the same law, or an FMU of the
    same name or the same contents (a rebuilt FMU keeps its name; a renamed one its digest)."""
    if made.external and other.external:
        return made.name == other.name or bool(made.sha256 and made.sha256 == other.sha256)
    if not made.external and not other.external:
        return made.name == other.name
    # before an FMU's name kept its suffix, a reference recorded its stem alone: still its own
    stem, fmu = (made, other) if other.external else (other, made)
    return stem.name not in LAWS and stem.name == Path(fmu.name).stem


def flyable(made, reference):
    """The law or checked FMU that flies the check of a reference `made` by it; bad input
    (ReferenceError, exit 2) naming the file where the FMU cannot be flown."""
    if not made.external:
        if made.name in LAWS:
            return made.name
        raise ReferenceError(f"regress: the reference {reference} was made by {made.name}, which is no registered "
                             f"law ({', '.join(LAWS)}), and it records no controller FMU: give --controller PATH.fmu")
    if made.fmu is None:
        raise ReferenceError(f"regress: the reference {reference} was made by the controller FMU {made.name} but "
                             "does not record its file: give --controller PATH.fmu")
    try:
        return check(made.fmu).renamed(made.name)
    except ControllerInterfaceError as e:
        raise ReferenceError(f"regress: the reference {reference} was made by the controller FMU {made.fmu} "
                             f"(controller-fmu, from the reference's folder), which cannot be flown: {e}; "
                             "give --controller PATH.fmu to fly it from elsewhere") from None


def changed(made, flying):
    """A line when the FMU flown is not the file that made the reference (its sha256 differs)."""
    if made is None or not made.sha256 or not isinstance(flying, ExternalController) or flying.digest == made.sha256:
        return None
    return (f"note: {flying.path} is not the file that made the reference (sha256 {flying.digest[:12]}..., "
            f"the reference's {made.sha256[:12]}...): the FMU has changed")
