from django.apps import AppConfig


class GeneratorConfig(AppConfig):
    name = "generator"

    def ready(self) -> None:
        # The robot layer reads the designed animations through this registration; it imports
        # nothing from the generator (robot < generator).
        from django.conf import settings

        from generator.designed import designed_animations
        from robot.catalogue import use_designed

        use_designed(lambda: designed_animations(settings.REBL_DATA))
