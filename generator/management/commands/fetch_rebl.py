"""``python manage.py fetch_rebl``: download (or copy) and verify the REBL-Pepper dataset."""
from django.conf import settings
from django.core.management.base import BaseCommand, CommandError

from generator.fetch import REPOSITORY, FetchError, fetch_rebl


class Command(BaseCommand):
    help = f"Download github.com/{REPOSITORY} (CC BY 4.0) or copy a local copy, and verify it."

    def add_arguments(self, parser):
        parser.add_argument("--from", dest="source", default=None,
                            help="a local copy of the dataset to verify and copy instead of downloading")
        parser.add_argument("--dest", default=None,
                            help="where to put the dataset (default: settings.REBL_DATA)")

    def handle(self, *args, **opts):
        dest = opts["dest"] or settings.REBL_DATA
        try:
            path = fetch_rebl(dest, source=opts["source"])
        except FetchError as exc:
            raise CommandError(str(exc)) from exc
        self.stdout.write(f"REBL-Pepper verified at {path} (36 animations, 5,074 frames); "
                          f"set REBL_DATA={path} if it is not the default")
