from django.apps import AppConfig


class StudyConfig(AppConfig):
    name = "study"

    def ready(self) -> None:
        from study import login_throttle  # noqa: F401  (connects the lockout log line)
