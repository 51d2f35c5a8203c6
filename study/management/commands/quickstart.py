"""python manage.py quickstart [--no-serve] [--addrport HOST:PORT] [--new-password] [--no-download]"""
from django.core.management.base import BaseCommand, CommandError

from study.quickstart import QuickstartError, check_port, prepare_demo, serve


class Command(BaseCommand):
    help = ("Migrate, import the stimuli (downloading the dataset when it is missing), create the demo study "
            "with participant links and the experimenter login, and start the development server (DEBUG off).")

    def add_arguments(self, parser):
        parser.add_argument("--no-serve", action="store_true", help="Do everything but start the server.")
        parser.add_argument("--addrport", default="127.0.0.1:8000",
                            help="Address and port to serve on, as for runserver (default 127.0.0.1:8000).")
        parser.add_argument("--links", type=int, default=5, help="Number of unused participant links to show (default 5).")
        parser.add_argument("--new-password", action="store_true",
                            help="Give the experimenter account a new password (by default the first run's is kept).")
        parser.add_argument("--no-download", action="store_true",
                            help="Do not download the REBL-Pepper dataset when it is missing; say how to get it.")

    def handle(self, *args, **options):
        try:
            if not options["no_serve"]:
                check_port(options["addrport"])  # before anything changes
            demo = prepare_demo(links=options["links"], new_password=options["new_password"],
                                download=not options["no_download"])
        except QuickstartError as exc:
            raise CommandError(str(exc)) from None
        base = f"http://{options['addrport']}"
        for note in demo.notes:
            self.stdout.write(note)
        self.stdout.write(f"\nStudy '{demo.study.name}' (virtual robot). Participant links:")
        for code in demo.codes:
            self.stdout.write(f"  {base}/p/{code}/")
        password = demo.password or "unchanged since it was first printed (--new-password sets a new one)"
        self.stdout.write(f"\nExperimenter pages: {base}/experimenter/  login: {demo.username}  password: {password}")
        if not options["no_serve"]:
            self.stdout.write("Stop the server with Ctrl+C; run quickstart again to start it again (it serves with "
                              "DEBUG off, so participants see the study's own pages; `DEBUG=true python manage.py "
                              f"runserver {options['addrport']}` serves with Django's debugging pages).")
            serve(options["addrport"])
