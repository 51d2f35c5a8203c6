"""``python manage.py play ANIMATION [--robot tcp://HOST:PORT | --study NAME]``: play one
animation on a robot, print the report. Ctrl-C or SIGTERM stops the robot, says what was seen of
the stop and the rest, and exits 130 / 143; a second one stops waiting on the robot."""
from django.core.management.base import BaseCommand, CommandError

from robot.animation import AnimationError
from robot.base import RobotError
from robot.catalogue import CatalogueError, find_animation
from robot.player import PlayInterrupted, play_animation
from study.lab.plays import configured_study


class Command(BaseCommand):
    help = ("Play one animation on a robot (prepared first: autonomous life off, awake, StandInit; "
            "rested after, autonomous life restored) and print the playback report. Ctrl-C stops the robot "
            "and reports what it saw; a second Ctrl-C stops waiting on it.")

    def add_arguments(self, parser):
        parser.add_argument("animation", help="a stimulus id (e.g. Happy_4, gen_neutral_high_LD3_5) or a .json/.csv animation file")
        parser.add_argument("--robot", default=None,
                            help="'virtual' or tcp://HOST:PORT (NAOqi, a real Pepper listens on 9559); default: the study's robot")
        parser.add_argument("--study", default=None, help="take the robot and library version of this study (default: the most recent study)")
        parser.add_argument("--owner", default=None, help="the study's experimenter (username), when several have a study of that name")

    def handle(self, *args, **options):
        try:
            # The study is looked up only when it is asked for or gives the robot (a bare
            # --robot plays a file or a designed animation without touching the database).
            study = configured_study(options["study"], options["owner"]) if options["study"] or not options["robot"] else None
            # A generated id names an animation of the study's own library version.
            animation = find_animation(options["animation"], study.library_id if study else None)
            report = play_animation(animation, options["robot"] or (study.robot_address if study else "virtual"))
        except PlayInterrupted as exc:
            raise CommandError(str(exc), returncode=exc.exit_code) from None
        except (AnimationError, CatalogueError, LookupError, RobotError) as exc:
            raise CommandError(str(exc)) from None
        self.stdout.write(report.summary())
        if not report.completed:
            raise CommandError(f"the animation did not complete: {report.reason}")
