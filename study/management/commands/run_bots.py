"""python manage.py run_bots --study S --participants N [--seed K] [--base-url URL [--behind-proxy] [--host H]]
[--into-live-study]"""
import statistics

import requests
from django.core.management.base import BaseCommand, CommandError

from study.bots import BotError, run_study_bots
from study.models import find_study
from study.participant.plan import PlanError


class Command(BaseCommand):
    help = ("Play N bot participants (kind 'bot': left out of the export and the analysis, deletable on the "
            "dashboard) through the study's real pages over HTTP, checking every page.")

    def add_arguments(self, parser):
        parser.add_argument("--study", required=True, help="Name of the study the bots take part in.")
        parser.add_argument("--owner", default=None,
                            help="Username of the study's experimenter, when several have a study of that name.")
        parser.add_argument("--participants", type=int, required=True, help="Number of bot participants (new links).")
        parser.add_argument("--seed", type=int, default=0, help="Seed of the bots' answers (default 0).")
        parser.add_argument("--base-url", default=None,
                            help="Server to use, e.g. http://127.0.0.1:8000 (default: serve this project in-process).")
        parser.add_argument("--speed", type=float, default=None,
                            help="Pace as a multiple of human speed, e.g. 10 (default: no waiting).")
        parser.add_argument("--behind-proxy", action="store_true",
                            help="Talk to --base-url as its TLS-terminating proxy does (X-Forwarded-Proto: https, "
                                 "Secure cookies over the plain-HTTP hop): a production bin/serve with "
                                 "BEHIND_PROXY=true, reached on loopback.")
        parser.add_argument("--host", default=None,
                            help="Host header to send, as the proxy passes it on (one of the server's ALLOWED_HOSTS, "
                                 "e.g. study.example.org); default: the host of --base-url.")
        parser.add_argument("--into-live-study", action="store_true",
                            help="Run the bots even though real participants have started the study (refused without it).")

    def handle(self, *args, **options):
        try:
            study = find_study(options["study"], options["owner"])
        except LookupError as exc:
            raise CommandError(str(exc)) from None
        if options["participants"] < 1:
            raise CommandError("--participants must be at least 1")
        if (options["behind_proxy"] or options["host"]) and not options["base_url"]:
            raise CommandError("--behind-proxy and --host need --base-url (the server to test)")
        try:
            results = run_study_bots(study, options["participants"], options["seed"], options["base_url"], options["speed"],
                                     behind_proxy=options["behind_proxy"], host=options["host"],
                                     into_live_study=options["into_live_study"])
        except (BotError, PlanError) as exc:
            raise CommandError(str(exc)) from None
        except requests.RequestException as exc:
            raise CommandError(f"cannot reach {options['base_url']}: {exc}") from None
        latencies = sorted(t for r in results for _, t in r.latencies)
        p50 = statistics.median(latencies) * 1000
        self.stdout.write(f"{sum(r.completed for r in results)} of {len(results)} bot participants completed "
                          f"{sum(r.pages for r in results)} pages, {len(latencies)} requests, median {p50:.1f} ms")
