"""python manage.py export_responses --study NAME --out DIR"""
from django.core.management.base import BaseCommand, CommandError

from study.export import export_responses
from study.models import Study


class Command(BaseCommand):
    help = "Write a study's responses as the CSV files of study-data-format.md."

    def add_arguments(self, parser):
        parser.add_argument("--study", required=True, help="Name of the study to export.")
        parser.add_argument("--out", required=True, help="Directory to write the CSV files to (created if needed).")

    def handle(self, *args, **options):
        try:
            study = Study.objects.get(name=options["study"])
        except Study.DoesNotExist:
            names = ", ".join(Study.objects.values_list("name", flat=True)) or "none"
            raise CommandError(f"no study named {options['study']!r} (studies: {names})") from None
        try:
            written = export_responses(study, options["out"])
        except OSError as exc:
            raise CommandError(f"cannot write to {options['out']}: {exc}") from None
        for name, path in written.items():
            self.stdout.write(f"{path}")
