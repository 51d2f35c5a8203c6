"""python manage.py free_abandoned: mark abandoned open-link participants and free their slots (for cron)."""
from django.core.management.base import BaseCommand

from study.online.recruitment import free_abandoned_everywhere


class Command(BaseCommand):
    help = ("Mark every study's unfinished open-link participants not heard from for the study's "
            "abandon_after_minutes as abandoned and give their slots back. Arrivals to a full study do this "
            "too; run it periodically so the dashboard and the export (which only reads) are current, e.g. "
            "every 10 minutes from cron: */10 * * * * cd /srv/study && .venv/bin/python manage.py free_abandoned -v 0")

    def handle(self, *args, **options):
        freed = free_abandoned_everywhere()
        if options["verbosity"] >= 1:
            for study, n in freed.items():
                self.stdout.write(f"{study}: {n} abandoned, slots freed")
            self.stdout.write(f"{sum(freed.values())} participants abandoned in {len(freed)} studies")
