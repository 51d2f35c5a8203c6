"""``python manage.py fake_pepper``: a simulated Pepper serving NAOqi over libqi until Ctrl-C."""
import threading

from django.core.management.base import BaseCommand, CommandError

from robot.base import RobotError
from robot.fake_pepper import FakePepper


class Command(BaseCommand):
    help = ("Serve a simulated Pepper (ALMotion, ALLeds, ALRobotPosture, ALAutonomousLife, ALMemory) over NAOqi's "
            "protocol; connect the study or `play --robot` to the address it prints.")

    def add_arguments(self, parser):
        parser.add_argument("--listen", default="tcp://127.0.0.1:9559", help="endpoint to listen on (default tcp://127.0.0.1:9559)")
        parser.add_argument("--speed", type=float, default=1.0, help="timeline speed factor (default 1: real time)")
        parser.add_argument("--drop-after", type=float, default=None,
                            help="drop every connection this many seconds into each angleInterpolation")
        parser.add_argument("--freeze-after", type=float, default=None,
                            help="stop answering anything (connections stay open) this many seconds into each angleInterpolation")
        parser.add_argument("--latency", type=float, default=0.0, help="delay every answer by this many seconds")
        parser.add_argument("--serial", nargs="*", default=(), metavar="SERVICE",
                            help="services that run one call at a time (e.g. ALMotion: a stop waits for the motion's end)")
        parser.add_argument("--cancel-delay", type=float, default=0.0,
                            help="a killed motion keeps going this many seconds (a robot slow to cancel)")

    def handle(self, *args, **options):
        try:
            pepper = FakePepper(options["speed"], options["latency"], options["drop_after"], options["freeze_after"],
                                serial=tuple(options["serial"]), cancel_delay=options["cancel_delay"])
            endpoint = pepper.serve(options["listen"])
        except (RobotError, ValueError) as exc:
            raise CommandError(str(exc)) from None
        self.stdout.write(f"fake Pepper listening on {endpoint} (Ctrl-C to stop)")
        try:
            threading.Event().wait()
        except KeyboardInterrupt:
            pass
        finally:
            pepper.close()
