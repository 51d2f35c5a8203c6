"""The study app's URL tables, composed from its sub-packages' own, as ``config.urls`` includes
them: the participant's (namespace ``study``: /p/<code>/..., /s/<study>/join/) and the
experimenter's (namespace ``experimenter``, under /experimenter/). The lab robot's twin view has
its own (``study.lab.urls``, namespace ``lab_robot``, under /robot/)."""
from study.experimenter import urls as experimenter
from study.online import urls as online
from study.participant import urls as participant
from study.wording import urls as wording

participant_urls = (participant.urlpatterns + online.participant_urlpatterns, "study")
experimenter_urls = (experimenter.urlpatterns + online.experimenter_urlpatterns + wording.experimenter_urlpatterns,
                     "experimenter")
