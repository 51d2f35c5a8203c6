"""python manage.py create_experimenter NAME: an account for the experimenter pages."""
import os

from django.core.management.base import BaseCommand, CommandError

from study.experimenter.accounts import AccountError, create_experimenter


class Command(BaseCommand):
    help = "Create an experimenter account (sees only the studies it creates) and print its password."

    def add_arguments(self, parser):
        parser.add_argument("username", help="the experimenter's login name")
        parser.add_argument("--password-env", metavar="VAR",
                            help="take the password from this environment variable (default: a random one, printed)")

    def handle(self, *args, **options):
        password = os.environ.get(options["password_env"]) if options["password_env"] else None
        if options["password_env"] and not password:
            raise CommandError(f"environment variable {options['password_env']} is not set")
        try:
            user, password = create_experimenter(options["username"], password)
        except AccountError as exc:
            raise CommandError(str(exc)) from None
        shown = "(from the environment)" if options["password_env"] else password
        self.stdout.write(f"experimenter {user.username} created; password: {shown}; log in at /experimenter/login/")
