"""The study's tables, one small module per concern.

- ``study``: a study and its participants (who, where in the flow, demographics, exclusion),
  and the counters that balance the participants' set orders.
- ``stimulus``: the animations any participant could be shown, with their provenance, the
  library versions the generated ones belong to, and each one as the participant's page gets it.
- ``trial``: what each participant was shown and answered (presentations, trials, Godspeed answers).
- ``recruitment``: open-link arrivals' platform ids (personal data, apart) and the cap's counter.
- ``play``: every play of an animation, and the lock row that lets one robot play one at a time.
"""
from study.models.play import Play, RobotLock
from study.models.recruitment import ExternalId, OpenLinkSlots
from study.models.stimulus import LibraryVersion, ServedAnimation, Stimulus
from study.models.study import Participant, SetOrderCount, Study, find_study
from study.models.trial import GodspeedAnswer, Presentation, Trial

__all__ = ["ExternalId", "GodspeedAnswer", "LibraryVersion", "OpenLinkSlots", "Participant", "Play", "Presentation", "RobotLock",
           "ServedAnimation", "SetOrderCount", "Stimulus", "Study", "Trial", "find_study"]
