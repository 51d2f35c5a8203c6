"""python manage.py export_responses --study NAME [--owner USER] --out DIR [--with-external-ids] [--include bots,preview]"""
from django.core.management.base import BaseCommand, CommandError

from study.export.responses import export_responses, parse_include
from study.models import find_study


class Command(BaseCommand):
    help = "Write a study's responses as the CSV files of study-data-format.md."

    def add_arguments(self, parser):
        parser.add_argument("--study", required=True, help="Name of the study to export.")
        parser.add_argument("--owner", default=None,
                            help="Username of the study's experimenter, when several have a study of that name.")
        parser.add_argument("--out", required=True, help="Directory to write the CSV files to (created if needed).")
        parser.add_argument("--with-external-ids", action="store_true",
                            help="Also write external_ids.csv: the recruiting platform's ids of open-link participants "
                                 "(personal data, for payment reconciliation; left out by default).")
        parser.add_argument("--include", default="",
                            help="Also export these kinds of test participant, comma-separated: bots (run_bots), "
                                 "preview (the experimenter's previews); e.g. --include bots,preview. People only by default.")

    def handle(self, *args, **options):
        try:
            study = find_study(options["study"], options["owner"])
        except LookupError as exc:
            raise CommandError(str(exc)) from None
        try:
            include = parse_include(options["include"])
        except ValueError as exc:
            raise CommandError(str(exc)) from None
        try:
            written = export_responses(study, options["out"], with_external_ids=options["with_external_ids"],
                                       include=include)
        except OSError as exc:
            raise CommandError(f"cannot write to {options['out']}: {exc}") from None
        for name, path in written.items():
            self.stdout.write(f"{path}")
