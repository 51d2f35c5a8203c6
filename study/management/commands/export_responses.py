"""python manage.py export_responses --study NAME [--owner USER] --out DIR"""
from django.core.management.base import BaseCommand, CommandError

from study.export import export_responses
from study.models import find_study


class Command(BaseCommand):
    help = "Write a study's responses as the CSV files of study-data-format.md."

    def add_arguments(self, parser):
        parser.add_argument("--study", required=True, help="Name of the study to export.")
        parser.add_argument("--owner", default=None,
                            help="Username of the study's experimenter, when several have a study of that name.")
        parser.add_argument("--out", required=True, help="Directory to write the CSV files to (created if needed).")

    def handle(self, *args, **options):
        try:
            study = find_study(options["study"], options["owner"])
        except LookupError as exc:
            raise CommandError(str(exc)) from None
        try:
            written = export_responses(study, options["out"])
        except OSError as exc:
            raise CommandError(f"cannot write to {options['out']}: {exc}") from None
        for name, path in written.items():
            self.stdout.write(f"{path}")
