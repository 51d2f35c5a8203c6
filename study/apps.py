from django.apps import AppConfig


class StudyConfig(AppConfig):
    name = "study"

    def ready(self) -> None:
        # The robot layer finds stimuli through this registration; it imports nothing from here.
        from robot.catalogue import use_stimuli
        from study.security import login_throttle  # noqa: F401  (connects the lockout log line)
        from study.stimuli.catalogue import StimulusCatalogue

        use_stimuli(StimulusCatalogue())
