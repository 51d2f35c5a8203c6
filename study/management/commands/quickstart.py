"""python manage.py quickstart [--no-serve]"""
from django.core.management import call_command
from django.core.management.base import BaseCommand, CommandError

from study.quickstart import QuickstartError, prepare_demo


class Command(BaseCommand):
    help = "Migrate, import the stimuli, create the demo study with participant links, and start the server."

    def add_arguments(self, parser):
        parser.add_argument("--no-serve", action="store_true", help="Do everything but start the server.")
        parser.add_argument("--addrport", default="127.0.0.1:8000", help="Address and port to serve on (default 127.0.0.1:8000).")
        parser.add_argument("--links", type=int, default=5, help="Number of unused participant links to show (default 5).")

    def handle(self, *args, **options):
        try:
            demo = prepare_demo(links=options["links"])
        except QuickstartError as exc:
            raise CommandError(str(exc)) from None
        base = f"http://{options['addrport']}"
        for note in demo.notes:
            self.stdout.write(note)
        self.stdout.write(f"\nStudy '{demo.study.name}' (virtual robot). Participant links:")
        for code in demo.codes:
            self.stdout.write(f"  {base}/p/{code}/")
        self.stdout.write(f"\nExperimenter pages: {base}/experimenter/  login: {demo.username}  password: {demo.password}")
        if not options["no_serve"]:
            call_command("runserver", options["addrport"], use_reloader=False)
